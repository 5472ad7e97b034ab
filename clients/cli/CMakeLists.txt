add_executable(coevo main.cc engine_commands.cc)
target_include_directories(coevo PRIVATE ${PROJECT_SOURCE_DIR}/clients)
target_link_libraries(coevo PRIVATE coevo_eval coevo_io CLI11::CLI11 absl::strings)
