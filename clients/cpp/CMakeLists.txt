# The C++ client library of the coevo service.
add_library(coevo_client client.cc)
target_include_directories(coevo_client PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/clients>)
target_link_libraries(coevo_client PUBLIC coevo_service_proto gRPC::grpc++ absl::status absl::statusor PRIVATE absl::strings)

# An elastic worker (coevo worker): asks pairs of a server, simulates them here, tells them.
add_library(coevo_worker worker.cc)
target_link_libraries(coevo_worker PUBLIC coevo_client coevo_eval PRIVATE coevo_experiment coevo_optimizers absl::strings)
