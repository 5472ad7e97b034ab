# The installed package as a user's project sees it (cmake --install, then find_package). In a
# sanitizer build the consumer compiles and links with the same sanitizers.
list(JOIN COEVO_SANITIZE_FLAGS " " _coevo_consumer_flags)
add_test(NAME install.consumer_project_builds_and_runs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CXX_COMPILER} "${_coevo_consumer_flags}")
set_tests_properties(install.consumer_project_builds_and_runs PROPERTIES TIMEOUT 400)

coevo_scale_timeouts()
coevo_integration_test(install.consumer_project_builds_and_runs 10)
coevo_check_integration_tier()
