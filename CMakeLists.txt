# primrecon: feature-preserving reconstruction of CAD parts from point clouds.
# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
project(primrecon VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PRIMRECON_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PRIMRECON_FUZZ "Build libFuzzer targets for the readers (needs clang)" OFF)
option(PRIMRECON_TESTS "Build the test suite" ON)

include(cmake/warnings.cmake)
if(PRIMRECON_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# One module per pipeline stage; see docs/architecture.md.
add_subdirectory(src/core)
add_subdirectory(src/spatial)
add_subdirectory(src/io)
add_subdirectory(src/primitives)
add_subdirectory(src/poisson)
add_subdirectory(src/connectivity)
add_subdirectory(src/segmentation)
add_subdirectory(src/features)
add_subdirectory(src/denoise)
add_subdirectory(src/rpd)
add_subdirectory(src/reconstruction)
add_subdirectory(src/synth)
add_subdirectory(src/eval)
add_subdirectory(src/pipeline)

add_subdirectory(apps/primrecon)

if(PRIMRECON_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Benchmarks are built on request (`cmake --build build --target benchmarks`), not by default, to keep
# set-up and CI builds short.
add_subdirectory(bench EXCLUDE_FROM_ALL)
if(PRIMRECON_FUZZ)
  add_subdirectory(fuzz)
endif()
