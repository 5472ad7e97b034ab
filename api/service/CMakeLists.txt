# The gRPC service: the registry of experiments, the commit log, the evaluation service, the
# handlers, its tokens and TLS files (OpenSSL's libcrypto, which gRPC uses too, checks certificates
# and keys and hashes tokens). It links no back end: no store, no physics library
# (tests/architecture: the test that says so).
find_package(OpenSSL REQUIRED)
add_library(coevo_service admission.cc auth.cc clock.cc commit_log.cc executor.cc evaluation_service.cc experiment.cc
                          experiment_ask_tell.cc experiment_run.cc lease_pool.cc registry.cc service.cc
                          tell_ledger.cc threads.cc tls.cc undecodable_request.cc)
target_include_directories(coevo_service PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_service PUBLIC coevo_spec coevo_evaluator coevo_store coevo_service_proto gRPC::grpc++
                                           absl::synchronization
                                    PRIVATE coevo_sim_params absl::strings absl::str_format absl::time OpenSSL::Crypto
                                            Threads::Threads)

# `coevo serve`'s server: the service over the back ends it wires (SQLite, evaluations in this
# process), gRPC's health service, limits and a graceful shutdown.
add_library(coevo_api server.cc)
target_include_directories(coevo_api PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_api PUBLIC coevo_service coevo_experiment coevo_eval coevo_sqlite_store gRPC::grpc++
                                PRIVATE absl::strings)
