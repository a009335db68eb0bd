# libFuzzer targets, one per reader: cmake -DPRIMRECON_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++.
# Run them with scripts/fuzz.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PRIMRECON_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
set(fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
# Coverage instrumentation for the code under test.
foreach(lib primrecon_core primrecon_io)
  target_compile_options(${lib} PRIVATE ${fuzz_flags} -fsanitize=fuzzer-no-link)
endforeach()
foreach(format ply xyz off obj stl)
  add_executable(fuzz_${format} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE PRIMRECON_FUZZ_FORMAT=${format})
  target_compile_options(fuzz_${format} PRIVATE ${fuzz_flags} -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${format} PRIVATE primrecon::io)
  primrecon_warnings(fuzz_${format})
endforeach()
