# Experiments: specs, local runs and their run directories.
add_library(coevo_experiment experiment_spec.cc local_run.cc physics_check.cc statistics.cc)
target_include_directories(coevo_experiment PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(coevo_experiment PUBLIC coevo_optimizers coevo_model coevo_proto
                                       PRIVATE coevo_eval coevo_sim coevo_io absl::strings)

# The gRPC service: the registry of experiments, the SQLite store, the server.
find_package(SQLite3 REQUIRED)
add_library(coevo_api store.cc commit_log.cc executor.cc evaluation_service.cc lease_pool.cc registry.cc service.cc server.cc)
target_include_directories(coevo_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(coevo_api PUBLIC coevo_experiment coevo_eval coevo_service_proto gRPC::grpc++
                                PRIVATE coevo_sim SQLite::SQLite3 absl::strings Threads::Threads)
