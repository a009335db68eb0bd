# Benchmarks: speed and memory figures live here, never in unit tests. See bench/README.md.
# Restricted Voronoi / power diagram + dual: 10k / 50k / 100k / 1M seeds on a torus.
add_executable(bench_rpd bench_rpd.cpp)
target_link_libraries(bench_rpd PRIVATE primrecon::rpd)
primrecon_warnings(bench_rpd)
# I/O: 10M-point binary PLY write/read vs a raw read of the same file.
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE primrecon::io)
primrecon_warnings(bench_io)
