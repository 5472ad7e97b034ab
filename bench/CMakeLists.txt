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
