# The primrecon command-line tool: one cmd_<name>.cpp per subcommand.
add_executable(primrecon main.cpp cli.cpp)
target_link_libraries(primrecon PRIVATE primrecon::core primrecon::spatial CLI11::CLI11)
target_compile_definitions(primrecon PRIVATE PRIMRECON_VERSION="${PROJECT_VERSION}")
primrecon_warnings(primrecon)
target_sources(primrecon PRIVATE cmd_info.cpp cmd_convert.cpp cmd_normalize.cpp)
target_link_libraries(primrecon PRIVATE primrecon::io)
set_target_properties(primrecon PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
