# The C++ client library of the coevo service.
add_library(coevo_client client.cc)
target_include_directories(coevo_client PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/clients>)
target_link_libraries(coevo_client PUBLIC coevo_service_proto gRPC::grpc++ absl::status absl::statusor PRIVATE absl::strings)

# An elastic worker (coevo worker): asks pairs of a server, simulates them here, tells them.
add_library(coevo_worker worker.cc)
target_link_libraries(coevo_worker PUBLIC coevo_client coevo_eval PRIVATE coevo_experiment coevo_optimizers absl::strings)

# An example: an NLopt loop in the client owns the controller population of a server's
# experiment (docs/EMBEDDING.md); its test is tests/clients/external_population_test.sh.
find_package(NLopt CONFIG REQUIRED)
find_package(Threads REQUIRED)
add_executable(coevo_nlopt_population examples/nlopt_population.cc)
target_link_libraries(coevo_nlopt_population PRIVATE coevo_client NLopt::nlopt Threads::Threads absl::strings)
