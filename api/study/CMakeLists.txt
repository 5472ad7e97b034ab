# Studies (coevo paper, coevo compare): their design, runs, rank tests and tables.
add_library(coevo_study design.cc run_files.cc runs.cc tables.cc text.cc)
target_include_directories(coevo_study PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_study PUBLIC coevo_experiment coevo_evaluator coevo_model coevo_proto
                                  PRIVATE coevo_sim coevo_io absl::strings absl::str_format)
