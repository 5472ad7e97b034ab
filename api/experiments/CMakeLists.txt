# Specs: resolved, checked and costed, with no physics library (the engines' parameter rows only).
add_library(coevo_spec experiment_cost.cc experiment_spec.cc quote.cc)
target_include_directories(coevo_spec PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_spec PUBLIC coevo_optimizers coevo_model coevo_proto PRIVATE coevo_io coevo_sim_params absl::strings)

# Experiments run here: local runs and their run directories, the physics check, statistics.
add_library(coevo_experiment local_run.cc physics_check.cc statistics.cc)
target_include_directories(coevo_experiment PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_experiment PUBLIC coevo_spec coevo_eval coevo_optimizers coevo_model coevo_proto
                                       PRIVATE coevo_sim coevo_io absl::strings)
