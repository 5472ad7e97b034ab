# The Evaluator interface alone: what the optimizers may see of the engine.
add_library(coevo_evaluator INTERFACE)
target_include_directories(coevo_evaluator INTERFACE ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(coevo_evaluator INTERFACE coevo_proto coevo_model absl::statusor)

# Its Bullet implementation, oneTBB-parallel.
add_library(coevo_eval bullet_evaluator.cc)
target_link_libraries(coevo_eval PUBLIC coevo_evaluator coevo_sim PRIVATE TBB::tbb absl::strings)
