# The Evaluator interface and MakeEvaluator, with no back end: what the optimizers and the service
# see of the engine.
add_library(coevo_evaluator evaluator.cc)
target_include_directories(coevo_evaluator PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/engine>)
target_link_libraries(coevo_evaluator PUBLIC coevo_proto coevo_model absl::statusor PRIVATE absl::strings)

# The back ends, each a library and a row of `--evaluator` (coevo_evaluator_backend,
# cmake/CoevoTables.cmake). Adding one: its files, its library and its call.
#
# In this process, oneTBB-parallel, in whichever engine the physics names: the default.
add_library(coevo_eval local_evaluator.cc)
target_link_libraries(coevo_eval PUBLIC coevo_evaluator coevo_sim PRIVATE TBB::tbb absl::strings)
coevo_evaluator_backend(coevo_eval eval/local_evaluator.h coevo::eval::LocalBackend)

# Its MPI back end: pairs evaluated on worker ranks (mpirun -np N coevo run --evaluator mpi).
# The C API from C++ (MPI_CXX_SKIP_MPICXX: not the deprecated C++ bindings).
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI REQUIRED COMPONENTS CXX)
add_library(coevo_mpi_eval mpi_evaluator.cc)
target_link_libraries(coevo_mpi_eval PUBLIC coevo_evaluator PRIVATE coevo_eval coevo_sim MPI::MPI_CXX TBB::tbb
                                     absl::strings)
coevo_evaluator_backend(coevo_mpi_eval eval/mpi_evaluator.h coevo::eval::MpiBackend)
