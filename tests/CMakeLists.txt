# coevo_add_test(NAME SOURCES... LIBS ... [LABELS ...]): one GoogleTest binary, its tests discovered
# by ctest (with LABELS, for `ctest -L`). Under ThreadSanitizer (COEVO_SANITIZE=thread) it also
# carries sanitizers/tsan_absl_sync.cc, which tells TSan what Debian's abseil locks do, and
# sanitizers/tsan_tbb_serial.cc, which keeps TBB's tasks on the thread that starts them.
function(coevo_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock_main)
  if("thread" IN_LIST COEVO_SANITIZERS)
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sanitizers/tsan_absl_sync.cc
                                   ${PROJECT_SOURCE_DIR}/tests/sanitizers/tsan_tbb_serial.cc)
    target_link_libraries(${name} PRIVATE absl::synchronization absl::time TBB::tbb ${CMAKE_DL_LIBS})
  endif()
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(optimizers)
add_subdirectory(api)
add_subdirectory(clients)
add_subdirectory(install)
add_subdirectory(sanitizers)
