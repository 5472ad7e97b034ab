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
  external_optimizer.cc
  controller_optimizers.cc
  joint_ga.cc
  coevolution.cc coevolution_external.cc coevolution_options.cc coevolution_run.cc coevolution_state.cc)

# The controller optimizers, a row each of ControllerOptimizers() in this order (a row's `resolve`
# may read the rows' before it): the function that gives its row, then its own files.
# Adding one: its files and its line here (docs/ARCHITECTURE.md, "Adding things").
coevo_controller_optimizer(ControllerGaRow controller_ga.cc controller_ga_row.cc)
coevo_controller_optimizer(NloptRow nlopt_optimizer.cc nlopt_row.cc)
coevo_controller_optimizer(ExternalControllersRow external_controllers_row.cc)
coevo_controller_optimizer(RandomSearchRow random_search.cc random_search_row.cc)
coevo_write_controller_optimizer_table(${CMAKE_CURRENT_BINARY_DIR}/generated/optimizers/controller_optimizer_table.h)

target_include_directories(coevo_optimizers PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(coevo_optimizers
  PUBLIC coevo_evaluator coevo_model coevo_proto absl::status absl::statusor absl::span
  PRIVATE coevo_io NLopt::nlopt Threads::Threads absl::strings)
