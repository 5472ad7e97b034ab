# The optimizers: ask/tell interface, the paper's two GAs, the NLopt adapter and the
# co-evolution coordinator. They see the engine only through the Evaluator interface and the
# pure model's random, controller and motion helpers; never Bullet, never gRPC.
find_package(NLopt CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_library(coevo_optimizers
  optimizer.cc
  generation_ledger.cc
  generational_optimizer.cc
  configuration_ga.cc
  controller_ga.cc
  nlopt_optimizer.cc
  external_optimizer.cc
  controller_optimizers.cc
  coevolution.cc)
target_include_directories(coevo_optimizers PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(coevo_optimizers
  PUBLIC coevo_evaluator coevo_model coevo_proto absl::status absl::statusor absl::span
  PRIVATE NLopt::nlopt Threads::Threads absl::strings)
