# GoogleTest suites, one executable per topic, run through ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# primrecon_test(name SOURCES ... LIBS ...)
function(primrecon_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE PRIMRECON_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                             PRIMRECON_BINARY="$<TARGET_FILE:primrecon>")
  primrecon_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

primrecon_test(test_core SOURCES test_core.cpp LIBS primrecon::core)
primrecon_test(test_kdtree SOURCES test_kdtree.cpp LIBS primrecon::spatial)
primrecon_test(test_fit SOURCES test_fit.cpp LIBS primrecon::primitives)
primrecon_test(test_segmentation SOURCES test_segmentation.cpp LIBS primrecon::segmentation)
primrecon_test(test_rpd SOURCES test_rpd.cpp LIBS primrecon::rpd)
primrecon_test(test_features SOURCES test_features.cpp LIBS primrecon::features)
primrecon_test(test_denoise SOURCES test_denoise.cpp LIBS primrecon::denoise primrecon::features)
primrecon_test(test_eval SOURCES test_eval.cpp LIBS primrecon::eval)
primrecon_test(test_eval_segmentation SOURCES test_eval_segmentation.cpp LIBS primrecon::eval)
