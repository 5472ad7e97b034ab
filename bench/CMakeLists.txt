# Benchmarks print figures; they pass or fail nothing.
add_executable(coevo_bench_eval eval_bench.cc)
target_link_libraries(coevo_bench_eval PRIVATE coevo_eval coevo_sim TBB::tbb)

add_executable(coevo_bench_service service_bench.cc)
target_link_libraries(coevo_bench_service PRIVATE coevo_api coevo_client coevo_experiment)

add_executable(coevo_bench_experiment_memory experiment_memory_bench.cc)
target_link_libraries(coevo_bench_experiment_memory PRIVATE coevo_api coevo_experiment)

# The same batches on MPI worker ranks and in one process (run the former under mpirun).
add_executable(coevo_bench_mpi mpi_bench.cc)
target_link_libraries(coevo_bench_mpi PRIVATE coevo_mpi_eval coevo_eval coevo_sim)

# The service under a soak of many clients creating, running and deleting experiments.
add_executable(coevo_bench_soak soak_bench.cc)
target_link_libraries(coevo_bench_soak PRIVATE coevo_client CLI11::CLI11)

# coevo dashboard over the service: Ask+Tell with and without open pages, event latency, big lists
# and long histories (bench/dashboard_bench.sh adds the pages' times in Chromium).
add_executable(coevo_bench_dashboard dashboard_bench.cc)
target_link_libraries(coevo_bench_dashboard PRIVATE coevo_dashboard coevo_api coevo_client coevo_io PkgConfig::HTTPLIB
                                                    absl::strings)
