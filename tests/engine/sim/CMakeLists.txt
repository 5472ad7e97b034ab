coevo_add_test(sim_world_test SOURCES world_test.cc LIBS coevo_sim)
coevo_add_test(sim_rollout_test SOURCES rollout_test.cc LIBS coevo_sim)
coevo_add_test(sim_params_test SOURCES params_test.cc LIBS coevo_sim)
coevo_add_test(sim_engine_equivalence_test SOURCES engine_equivalence_test.cc LIBS coevo_sim)
