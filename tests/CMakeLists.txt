# coevo_add_test(NAME SOURCES... LIBS ...): one GoogleTest binary, its tests discovered by ctest.
function(coevo_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(engine)
add_subdirectory(optimizers)
add_subdirectory(api)
add_subdirectory(clients)
add_subdirectory(install)
