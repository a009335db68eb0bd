# Warnings for the project's own targets only (third-party headers are SYSTEM includes).
function(primrecon_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Wno-unused-parameter
                                           $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>)
endfunction()

# primrecon_module(name SOURCES ... DEPS ...): a pipeline module as a static library.
function(primrecon_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(primrecon_${name} STATIC ${M_SOURCES})
  add_library(primrecon::${name} ALIAS primrecon_${name})
  target_include_directories(primrecon_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(primrecon_${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  set_target_properties(primrecon_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  primrecon_warnings(primrecon_${name})
endfunction()
