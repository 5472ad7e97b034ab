add_executable(coevo main.cc engine_commands.cc run_commands.cc plot_command.cc plotting.cc run_files.cc study_commands.cc)
target_include_directories(coevo PRIVATE ${PROJECT_SOURCE_DIR}/clients)
target_link_libraries(coevo PRIVATE coevo_experiment coevo_eval coevo_sim coevo_io CLI11::CLI11 absl::strings)
