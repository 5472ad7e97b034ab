# The dashboard (clients/dashboard): its rows, its two sources and its web server.
coevo_add_test(dashboard_rows_test SOURCES rows_test.cc LIBS coevo_dashboard)
coevo_add_test(dashboard_runs_source_test SOURCES runs_source_test.cc LIBS coevo_dashboard coevo_experiment coevo_io absl::strings)
coevo_add_test(dashboard_service_source_test SOURCES service_source_test.cc LIBS coevo_dashboard coevo_api)
coevo_add_test(dashboard_server_test SOURCES server_test.cc
               LIBS coevo_dashboard coevo_api coevo_experiment coevo_io PkgConfig::HTTPLIB)
