# The coevo CLI as a user runs it: outputs, determinism across processes, and bad input.
add_test(NAME cli.coevo_command_line
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:coevo>)
set_tests_properties(cli.coevo_command_line PROPERTIES TIMEOUT 300)
