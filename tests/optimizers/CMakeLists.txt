# The optimizers with a FakeEvaluator: no Bullet. The NLopt test also calls nlopt_optimize itself.
find_package(NLopt CONFIG REQUIRED)
coevo_add_test(optimizer_test SOURCES optimizer_test.cc LIBS coevo_optimizers)
coevo_add_test(generation_ledger_test SOURCES generation_ledger_test.cc LIBS coevo_optimizers)
coevo_add_test(configuration_ga_test SOURCES configuration_ga_test.cc LIBS coevo_optimizers)
coevo_add_test(controller_ga_test SOURCES controller_ga_test.cc LIBS coevo_optimizers)
coevo_add_test(nlopt_optimizer_test SOURCES nlopt_optimizer_test.cc
               LIBS coevo_optimizers NLopt::nlopt)
coevo_add_test(coevolution_test SOURCES coevolution_test.cc LIBS coevo_optimizers)
coevo_add_test(external_optimizer_test SOURCES external_optimizer_test.cc LIBS coevo_optimizers)
coevo_add_test(random_search_test SOURCES random_search_test.cc LIBS coevo_optimizers)
coevo_add_test(joint_ga_test SOURCES joint_ga_test.cc LIBS coevo_optimizers)
