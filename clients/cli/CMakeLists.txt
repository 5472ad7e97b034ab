# The replay viewer (clients/viz) and three.js (installed there by `npm ci`, see scripts/setup.sh)
# are inlined into the binary, so that every page it writes opens from disk with no network.
include(CoevoEmbed)
set(COEVO_VIZ_DIR ${PROJECT_SOURCE_DIR}/clients/viz)
set(COEVO_THREE_JS ${COEVO_VIZ_DIR}/node_modules/three/build/three.module.min.js CACHE FILEPATH
    "three.js ES module build inlined into the replay pages (clients/viz: npm ci)")
if(NOT EXISTS ${COEVO_THREE_JS})
  message(WARNING "${COEVO_THREE_JS} is missing (run `npm ci` in clients/viz): "
                  "coevo replay, report and snapshot will refuse to run")
endif()
coevo_embed_text(${CMAKE_CURRENT_BINARY_DIR}/generated/cli/viz_assets.h coevo::cli::assets
                 ThreeJs ${COEVO_THREE_JS}
                 ViewerJs ${COEVO_VIZ_DIR}/viewer.js
                 ViewerCss ${COEVO_VIZ_DIR}/viewer.css
                 ReportCss ${COEVO_VIZ_DIR}/report.css)

add_executable(coevo main.cc backend_tables.cc common_flags.cc engine_commands.cc run_commands.cc plot_command.cc plotting.cc
               study_commands.cc physics_check_command.cc replay_page.cc viz_commands.cc service_commands.cc
               worker_command.cc dashboard_command.cc)
target_include_directories(coevo PRIVATE ${PROJECT_SOURCE_DIR}/clients ${CMAKE_CURRENT_BINARY_DIR}/generated)
coevo_optimize_for_compile_time(coevo)
# The subcommands' table, in the order `coevo --help` lists them: each a
# `void RegisterX(CLI::App& app, int* exit_code)` defined in one of the sources above (service's
# adds serve, submit, status, watch, best, cancel and delete). Adding a command: its file above and
# its function here (cli/command_table.h, generated, is what main.cc reads).
set(COEVO_CLI_COMMANDS RegisterRobots RegisterEvaluate RegisterRun RegisterAlgorithms RegisterPlot RegisterPaper
                       RegisterCompare RegisterReplay RegisterReport RegisterSnapshot RegisterPhysicsCheck
                       RegisterService RegisterWorker RegisterDashboard)
coevo_x_macro(COEVO_CLI_COMMANDS "${COEVO_CLI_COMMANDS}" "" ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/command_table.h)
target_link_libraries(coevo PRIVATE coevo_api coevo_study coevo_dashboard coevo_client coevo_worker coevo_experiment coevo_eval coevo_mpi_eval coevo_sim coevo_io
                                    CLI11::CLI11 absl::strings)
# --evaluator's table: every coevo_evaluator_backend (engine/eval/CMakeLists.txt), linked.
coevo_link_evaluator_backends(coevo ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/evaluator_backend_table.h)
# --store's table: every coevo_store_backend (api/CMakeLists.txt), linked.
coevo_link_store_backends(coevo ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/store_backend_table.h)
