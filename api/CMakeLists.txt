# Experiments: specs, local runs and their run directories. (The gRPC service joins this layer.)
add_library(coevo_experiment experiment_spec.cc local_run.cc)
target_include_directories(coevo_experiment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(coevo_experiment PUBLIC coevo_optimizers coevo_model coevo_proto
                                       PRIVATE coevo_eval coevo_sim coevo_io absl::strings)
