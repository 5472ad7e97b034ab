# Experiments: specs, local runs and their run directories.
add_library(coevo_experiment experiment_cost.cc experiment_spec.cc local_run.cc physics_check.cc quote.cc statistics.cc)
target_include_directories(coevo_experiment PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_experiment PUBLIC coevo_optimizers coevo_model coevo_proto
                                       PRIVATE coevo_eval coevo_sim coevo_io absl::strings)

# Studies (coevo paper, coevo compare): their design, runs, rank tests and tables (api/study).
add_library(coevo_study study/design.cc study/run_files.cc study/runs.cc study/tables.cc study/text.cc)
target_include_directories(coevo_study PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_study PUBLIC coevo_experiment coevo_evaluator coevo_model coevo_proto
                                  PRIVATE coevo_sim coevo_io absl::strings absl::str_format)

# The store interface alone (store.h): what the registry sees of storage, no SQLite, no gRPC.
add_library(coevo_store INTERFACE)
target_include_directories(coevo_store INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_store INTERFACE coevo_proto absl::status absl::statusor)

# Its SQLite implementation, the embedded default.
find_package(SQLite3 REQUIRED)
add_library(coevo_sqlite_store experiment_id.cc sqlite_store.cc)
target_link_libraries(coevo_sqlite_store PUBLIC coevo_store absl::synchronization PRIVATE SQLite::SQLite3 absl::strings)

# The gRPC service: the registry of experiments, the server (over the SQLite store), its tokens
# and TLS files (OpenSSL's libcrypto, which gRPC uses too, checks certificates and keys and
# hashes tokens).
find_package(OpenSSL REQUIRED)
add_library(coevo_api auth.cc clock.cc commit_log.cc executor.cc evaluation_service.cc experiment.cc experiment_run.cc lease_pool.cc registry.cc
                      service.cc server.cc tell_ledger.cc tls.cc undecodable_request.cc)
target_include_directories(coevo_api PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_api PUBLIC coevo_experiment coevo_eval coevo_service_proto coevo_sqlite_store gRPC::grpc++
                                       absl::synchronization
                                PRIVATE coevo_sim absl::strings absl::str_format absl::time OpenSSL::Crypto
                                        Threads::Threads)
