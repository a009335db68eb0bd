# Benchmarks: speed and memory figures live here, never in unit tests. See bench/README.md.
# Stage 1: normal orientation vs. CGAL's mst_orient_normals (CGAL only in bench_normals_cgal.cpp).
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_executable(bench_normals bench_normals.cpp bench_normals_cgal.cpp)
  target_link_libraries(bench_normals PRIVATE primrecon::connectivity primrecon::io CGAL::CGAL)
  primrecon_warnings(bench_normals)
endif()
# Stage 1: screened Poisson time / memory / thread pinning, and build_connectivity end to end.
add_executable(bench_poisson bench_poisson.cpp)
target_link_libraries(bench_poisson PRIVATE primrecon::connectivity)
primrecon_warnings(bench_poisson)
# Restricted Voronoi / power diagram + dual: 10k / 50k / 100k / 1M seeds on a torus.
add_executable(bench_rpd bench_rpd.cpp)
target_link_libraries(bench_rpd PRIVATE primrecon::rpd primrecon::io)
primrecon_warnings(bench_rpd)
# I/O: 10M-point binary PLY write/read vs a raw read of the same file.
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE primrecon::io)
primrecon_warnings(bench_io)
# Stage 2: the GA vs CGAL Efficient RANSAC and region growing (CGAL only in bench_segmentation_cgal.cpp).
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_library(bench_segmentation_cgal STATIC bench_segmentation_cgal.cpp)
  target_link_libraries(bench_segmentation_cgal PUBLIC primrecon::primitives CGAL::CGAL)
  add_executable(bench_segmentation bench_segmentation.cpp)
  target_link_libraries(bench_segmentation PRIVATE primrecon::pipeline primrecon::segmentation primrecon::connectivity primrecon::eval primrecon::io
                                                   bench_segmentation_cgal)
  primrecon_warnings(bench_segmentation)
endif()
# Stages 3 + 4: features vs CGAL VCM / edge-aware upsampling, denoising vs CGAL jet / bilateral
# smoothing, the xi ablation and the 50k-point timing (CGAL only in bench_denoise_cgal.cpp).
find_package(CGAL QUIET)
if(CGAL_FOUND)
  add_library(bench_denoise_cgal STATIC bench_denoise_cgal.cpp)
  target_link_libraries(bench_denoise_cgal PUBLIC primrecon::core CGAL::CGAL)
  add_executable(bench_denoise bench_denoise.cpp)
  target_link_libraries(bench_denoise PRIVATE primrecon::denoise primrecon::features primrecon::pipeline primrecon::io
                        primrecon::eval bench_denoise_cgal)
  add_executable(bench_features bench_features.cpp)
  target_link_libraries(bench_features PRIVATE primrecon::denoise primrecon::features primrecon::pipeline primrecon::io
                        primrecon::eval bench_denoise_cgal)
  # Issue 6 diagnosis: per true sharp curve, its recall and the GA patches along it.
  add_executable(bench_features_diag bench_features_diag.cpp)
  target_link_libraries(bench_features_diag PRIVATE primrecon::denoise primrecon::features primrecon::pipeline
                        primrecon::io primrecon::eval bench_denoise_cgal)
  primrecon_warnings(bench_denoise)
  primrecon_warnings(bench_features)
  primrecon_warnings(bench_features_diag)
endif()
# bench/run's CGAL baselines on files: jet smoothing / edge-aware upsampling (then `primrecon
# poisson`), Efficient RANSAC / region growing (then `primrecon eval --primitives`).
if(CGAL_FOUND)
  add_executable(baseline_cgal baseline_cgal.cpp)
  target_link_libraries(baseline_cgal PRIVATE primrecon::connectivity primrecon::pipeline primrecon::io
                        bench_denoise_cgal bench_segmentation_cgal)
  primrecon_warnings(baseline_cgal)
endif()
# Issue 7 diagnosis: where a reconstructed mesh is farther than tau from the ground truth, by GT
# face and by the status of the output points there (feature / projected / left by eq. 3.1).
add_executable(bench_mesh_errors bench_mesh_errors.cpp)
target_link_libraries(bench_mesh_errors PRIVATE primrecon::eval primrecon::io)
primrecon_warnings(bench_mesh_errors)
# Issue 6 diagnosis: per-point distances to meshes (GT, base surface) for a numpy script.
add_executable(bench_point_distances bench_point_distances.cpp)
target_link_libraries(bench_point_distances PRIVATE primrecon::eval primrecon::io)
primrecon_warnings(bench_point_distances)
# Issues 4 and 5: the ceiling the noise sets (nearest-true-face orientation and labels).
add_executable(bench_oracle bench_oracle.cpp)
target_link_libraries(bench_oracle PRIVATE primrecon::eval primrecon::io primrecon::spatial nlohmann_json::nlohmann_json)
primrecon_warnings(bench_oracle)
# `cmake --build build --target benchmarks` builds every benchmark above.
add_custom_target(benchmarks)
foreach(b bench_normals bench_poisson bench_rpd bench_denoise bench_features bench_io bench_segmentation bench_mesh_errors bench_point_distances bench_oracle
          baseline_cgal)
  if(TARGET ${b})
    add_dependencies(benchmarks ${b})
  endif()
endforeach()
