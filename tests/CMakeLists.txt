# coevo_add_test(NAME SOURCES... LIBS ... [LABELS ...]): one GoogleTest binary, its tests discovered
# by ctest (with LABELS, for `ctest -L`), its sources compiled for compile time
# (coevo_optimize_for_compile_time) and, under clang, over the precompiled header
# (coevo_use_test_pch, below). Under ThreadSanitizer (COEVO_SANITIZE=thread) it also
# carries sanitizers/tsan_absl_sync.cc, which tells TSan what Debian's abseil locks do, and
# sanitizers/tsan_tbb_serial.cc, which keeps TBB's tasks on the thread that starts them: the
# objects of coevo_tsan_support, compiled once and linked into each test binary.
if("thread" IN_LIST COEVO_SANITIZERS)
  add_library(coevo_tsan_support OBJECT sanitizers/tsan_absl_sync.cc sanitizers/tsan_tbb_serial.cc)
  target_link_libraries(coevo_tsan_support PUBLIC absl::synchronization absl::time TBB::tbb ${CMAKE_DL_LIBS})
endif()
# Under clang (the sanitizer builds) every test binary reuses one precompiled header of the
# third-party headers most tests parse and of the generated messages (precompiled.h):
# coevo_test_pch compiles it once, with the flags of a test source, without a timestamp in it, so
# that ccache can key the sources that use it. The ASan build's 48 test sources took 209 s of
# compile time without it, 117 s with it (docs/TESTING.md "Build time"). With GCC it is left out:
# GCC's image of the same headers is 269 MB and loads about as slowly as it parses (no gain).
# `-DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON` turns it off.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # CMake precompiles a target's header only beside a source of its own: an empty one.
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/precompiled.cc CONTENT "// tests/precompiled.h, precompiled\n")
  add_library(coevo_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/precompiled.cc)
  coevo_optimize_for_compile_time(coevo_test_pch)
  target_compile_options(coevo_test_pch PRIVATE -pthread "SHELL:-Xclang -fno-pch-timestamp")
  target_link_libraries(coevo_test_pch PRIVATE coevo_service_proto GTest::gmock absl::statusor
                                               absl::synchronization absl::time Eigen3::Eigen)
  target_precompile_headers(coevo_test_pch PRIVATE precompiled.h)
endif()

# coevo_use_test_pch(TARGET): TARGET's sources (a test's, compiled as coevo_optimize_for_compile_time
# says) take the precompiled header where there is one. clang refuses a precompiled header whose
# language options differ from the source's: -pthread (which only the targets that link gRPC get
# otherwise) is given to both. A test that needs other such options (another -O, -std, -fopenmp,
# sanitizer flags of its own) does not call it.
function(coevo_use_test_pch target)
  if(TARGET coevo_test_pch)
    target_compile_options(${target} PRIVATE -pthread)
    target_precompile_headers(${target} REUSE_FROM coevo_test_pch)
  endif()
endfunction()

function(coevo_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  coevo_unit_tier_needs(${name})
  coevo_optimize_for_compile_time(${name})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock_main)
  coevo_use_test_pch(${name})
  if("thread" IN_LIST COEVO_SANITIZERS)
    target_link_libraries(${name} PRIVATE coevo_tsan_support)
  endif()
  if(COEVO_SANITIZE)
    # A sanitizer build runs each binary as one ctest test, its cases in one process (as a run by
    # hand does): an ASan program takes about 0.17 s to start, and one process per case made 700
    # starts, about half of the stage's unit tier on 2 cores. The main build keeps a ctest test
    # per case (`ctest -R Registry.`).
    add_test(NAME ${name} COMMAND ${name})
    if(ARG_LABELS)
      set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
    endif()
  elseif(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# coevo_unit_tier_needs(TARGET...): the unit tier runs TARGET (a test binary, or a program a unit
# test calls). The target `coevo_unit_tier` (CMakeLists.txt) builds every such target and nothing
# else: what a build that runs only the unit tier needs. scripts/sanitize.sh's ASan stage builds
# it alone, so the CLI, which only the integration tier runs, is not compiled a second time there.
# A unit test whose program is missing from it fails there as "Could not find executable".
function(coevo_unit_tier_needs)
  set_property(GLOBAL APPEND PROPERTY COEVO_UNIT_TIER_TARGETS ${ARGN})
endfunction()

# coevo_integration_test(NAME SECONDS): NAME runs coevo's programs as a user does (the CLI, a live
# server, the browser pages, MPI, the Python client, the installed package): label `integration`.
# scripts/test.sh runs the unit tier (every other test) first and this tier after it; the sanitizer
# stage runs the unit tier only, so each integration test runs once in CI (docs/TESTING.md).
# SECONDS, about its time in a Release build on 2 cores, is its ctest COST: on a clean clone, with
# no timings of an earlier run, ctest still starts the longest first.
function(coevo_integration_test name seconds)
  set_tests_properties(${name} PROPERTIES LABELS integration COST ${seconds})
endfunction()

# coevo_check_integration_tier(): called last in a directory of such tests. Every test there that
# runs the programs from a shell script (cli.*, python.*, install.*) must be in the tier: one added
# without coevo_integration_test fails the configure, not CI's time.
function(coevo_check_integration_tier)
  get_property(_tests DIRECTORY PROPERTY TESTS)
  foreach(_test ${_tests})
    get_test_property(${_test} LABELS _labels)
    if(_test MATCHES "^(cli|python|install)\\." AND NOT "integration" IN_LIST _labels)
      message(FATAL_ERROR "test ${_test} runs the programs but is not in the integration tier: "
                          "call coevo_integration_test(${_test} SECONDS) beside its add_test")
    endif()
  endforeach()
endfunction()

add_subdirectory(proto)
add_subdirectory(engine)
add_subdirectory(optimizers)
add_subdirectory(api)
add_subdirectory(clients)
add_subdirectory(install)
add_subdirectory(sanitizers)
add_subdirectory(architecture)

