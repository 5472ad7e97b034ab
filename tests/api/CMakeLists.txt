coevo_add_test(api_experiment_spec_test SOURCES experiment_spec_test.cc LIBS coevo_experiment coevo_io)
coevo_add_test(api_local_run_test SOURCES local_run_test.cc LIBS coevo_experiment coevo_eval coevo_io)
coevo_add_test(api_service_test SOURCES service_test.cc LIBS coevo_api coevo_client)
coevo_add_test(api_service_limits_test SOURCES service_limits_test.cc LIBS coevo_api coevo_client)

# Kills a real `coevo serve` process: needs the binary.
add_executable(api_crash_recovery_test crash_recovery_test.cc)
target_include_directories(api_crash_recovery_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(api_crash_recovery_test PRIVATE coevo_api coevo_client GTest::gmock_main)
add_dependencies(api_crash_recovery_test coevo)
gtest_discover_tests(api_crash_recovery_test DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "COEVO_BIN=${PROJECT_BINARY_DIR}/clients/cli/coevo" TIMEOUT 300)
coevo_add_test(api_lease_pool_test SOURCES lease_pool_test.cc LIBS coevo_api)
coevo_add_test(api_registry_test SOURCES registry_test.cc LIBS coevo_api)
coevo_add_test(api_commit_log_test SOURCES commit_log_test.cc LIBS coevo_api)
# The store contract (store_conformance.cc), once per store: a new store adds its INSTANTIATE line.
coevo_add_test(api_store_conformance_test SOURCES store_conformance_test.cc store_conformance.cc
               LIBS coevo_sqlite_store absl::strings)
coevo_add_test(api_statistics_test SOURCES statistics_test.cc LIBS coevo_experiment)
coevo_add_test(api_quote_test SOURCES quote_test.cc LIBS coevo_experiment)
coevo_add_test(api_physics_check_test SOURCES physics_check_test.cc LIBS coevo_experiment coevo_model)
