# Benchmarks: speed and memory figures live here, never in unit tests. See bench/README.md.
# Restricted Voronoi / power diagram + dual: 10k / 50k / 100k / 1M seeds on a torus.
add_executable(bench_rpd bench_rpd.cpp)
target_link_libraries(bench_rpd PRIVATE primrecon::rpd)
primrecon_warnings(bench_rpd)
