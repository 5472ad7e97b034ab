# Specs: resolved, checked and costed, with no physics library (the engines' parameter rows only).
add_library(coevo_spec experiment_cost.cc experiment_spec.cc quote.cc)
target_include_directories(coevo_spec PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_spec PUBLIC coevo_optimizers coevo_model coevo_proto PRIVATE coevo_sim_params absl::strings)

# Experiments run here: local runs and their run directories, the physics check, statistics.
add_library(coevo_experiment local_run.cc physics_check.cc statistics.cc)
target_include_directories(coevo_experiment PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_experiment PUBLIC coevo_spec coevo_eval coevo_optimizers coevo_model coevo_proto
                                       PRIVATE coevo_sim coevo_io absl::strings)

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
coevo_store_backend(coevo_sqlite_store api/sqlite_store.h coevo::api::SqliteBackend)

# The gRPC service: the registry of experiments, the commit log, the evaluation service, the
# handlers, its tokens and TLS files (OpenSSL's libcrypto, which gRPC uses too, checks certificates
# and keys and hashes tokens). It links no back end: no store, no physics library
# (tests/api/link_closure: the test that says so).
find_package(OpenSSL REQUIRED)
add_library(coevo_service admission.cc auth.cc clock.cc commit_log.cc executor.cc evaluation_service.cc experiment.cc
                          experiment_run.cc lease_pool.cc registry.cc service.cc tell_ledger.cc tls.cc
                          undecodable_request.cc)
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
