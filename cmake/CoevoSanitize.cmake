# Sanitizer and fuzzing builds (docs/TESTING.md).
#
# COEVO_SANITIZE: a comma-separated list of sanitizers that every target of the build is compiled
# and linked with, among address, undefined and thread (address and thread exclude each other).
# `undefined` stops at the first report (-fno-sanitize-recover), so that any undefined behaviour
# fails the test that ran into it. Frame pointers and line tables are kept for readable reports,
# and the code is optimized at -O1 (after the build type's -O3, so it wins), as the sanitizers'
# documentation advises: reports stay exact, and it compiles in about half the time of -O3 on a
# 2-core machine, which a CI run that builds twice more than the main build needs.
#
# COEVO_BUILD_FUZZ: the libFuzzer targets of tests/fuzz (clang only). Every target of the build is
# then compiled with -fsanitize=fuzzer-no-link (coverage for the fuzzer; ordinary programs of the
# same build still run: the sanitizer runtime answers the coverage hooks), and the fuzz targets
# link libFuzzer's main with -fsanitize=fuzzer.
set(COEVO_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
option(COEVO_BUILD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang, with COEVO_SANITIZE)" OFF)

set(COEVO_SANITIZE_FLAGS "")
set(COEVO_SANITIZERS "")  # the list, for `if("thread" IN_LIST COEVO_SANITIZERS)`
if(COEVO_SANITIZE)
  string(REPLACE "," ";" COEVO_SANITIZERS "${COEVO_SANITIZE}")
  foreach(_s ${COEVO_SANITIZERS})
    if(NOT _s MATCHES "^(address|undefined|thread)$")
      message(FATAL_ERROR "COEVO_SANITIZE: '${_s}' is not one of address, undefined, thread")
    endif()
  endforeach()
  if("address" IN_LIST COEVO_SANITIZERS AND "thread" IN_LIST COEVO_SANITIZERS)
    message(FATAL_ERROR "COEVO_SANITIZE: address and thread cannot be combined")
  endif()
  list(APPEND COEVO_SANITIZE_FLAGS -fsanitize=${COEVO_SANITIZE} -fno-omit-frame-pointer)
  if("undefined" IN_LIST COEVO_SANITIZERS)
    list(APPEND COEVO_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${COEVO_SANITIZE_FLAGS} -gline-tables-only -O1)
  add_link_options(${COEVO_SANITIZE_FLAGS})
endif()

if(COEVO_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "COEVO_BUILD_FUZZ: libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  if(NOT COEVO_SANITIZE)
    message(FATAL_ERROR "COEVO_BUILD_FUZZ: fuzz with sanitizers (-DCOEVO_SANITIZE=address,undefined)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# A sanitizer build's programs run about twice as slow: COEVO_TIMEOUT_FACTOR multiplies the
# TIMEOUT of tests that run many of them. coevo_scale_timeouts() applies it to the tests of the
# calling directory.
if(COEVO_SANITIZE)
  set(COEVO_TIMEOUT_FACTOR 2)
else()
  set(COEVO_TIMEOUT_FACTOR 1)
endif()
function(coevo_scale_timeouts)
  get_property(_tests DIRECTORY PROPERTY TESTS)
  foreach(_test ${_tests})
    get_test_property(${_test} TIMEOUT _timeout)
    if(_timeout)
      math(EXPR _timeout "${COEVO_TIMEOUT_FACTOR} * ${_timeout}")
      set_tests_properties(${_test} PROPERTIES TIMEOUT ${_timeout})
    endif()
  endforeach()
endfunction()
