# The coevo CLI as a user runs it: outputs, determinism across processes, and bad input.
add_test(NAME cli.coevo_command_line
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:coevo>)
set_tests_properties(cli.coevo_command_line PROPERTIES TIMEOUT 300)

# Replay pages, reports and snapshots, and the pages opened in headless Chromium (Debian's
# chromium, driven by playwright-core from clients/viz; scripts/setup.sh installs both).
add_test(NAME cli.viz_replay_report_in_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz_test.sh $<TARGET_FILE:coevo> ${PROJECT_SOURCE_DIR}/clients/viz)
set_tests_properties(cli.viz_replay_report_in_browser PROPERTIES TIMEOUT 180)

# The Python client (clients/python) against a live `coevo serve`, with pytest.
if(COEVO_GRPC_PYTHON_PLUGIN)
  add_test(NAME python.client COMMAND /usr/bin/python3 -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.client PROPERTIES TIMEOUT 300
    ENVIRONMENT "COEVO_BIN=$<TARGET_FILE:coevo>;COEVO_PYTHON_STUBS=${PROJECT_BINARY_DIR}/python")
endif()

# coevo run with its evaluations on MPI worker ranks (mpirun from Debian's openmpi-bin).
add_test(NAME cli.mpi_ranks_match_one_process
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh $<TARGET_FILE:coevo>)
set_tests_properties(cli.mpi_ranks_match_one_process PROPERTIES TIMEOUT 480)

# Elastic workers (coevo worker) against a live coevo serve, with a worker and the server killed.
add_test(NAME cli.workers_complete_an_experiment
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/worker_test.sh $<TARGET_FILE:coevo>)
set_tests_properties(cli.workers_complete_an_experiment PROPERTIES TIMEOUT 300)
