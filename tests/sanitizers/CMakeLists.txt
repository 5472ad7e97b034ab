# In a sanitizer build (COEVO_SANITIZE), a defect per sanitizer that the build must report
# (canary.cc): each test passes only on the sanitizer's report, so that sanitizers that stopped
# working fail the suite. Label `sanitizers` (scripts/sanitize.sh's TSan stage runs it).
if(NOT COEVO_SANITIZE)
  return()
endif()
add_executable(sanitizer_canary canary.cc)
coevo_unit_tier_needs(sanitizer_canary)
target_link_libraries(sanitizer_canary PRIVATE absl::synchronization Threads::Threads)
if("thread" IN_LIST COEVO_SANITIZERS)
  target_sources(sanitizer_canary PRIVATE tsan_absl_sync.cc)
  target_link_libraries(sanitizer_canary PRIVATE absl::time ${CMAKE_DL_LIBS})
endif()

# sanitizer_check(NAME MODE REPORT): `sanitizer_canary MODE` must print REPORT.
function(sanitizer_check name mode report)
  add_test(NAME sanitizers.${name} COMMAND sanitizer_canary ${mode})
  set_tests_properties(sanitizers.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${report}" LABELS sanitizers)
endfunction()
if("address" IN_LIST COEVO_SANITIZERS)
  sanitizer_check(asan_reports_a_heap_overflow heap_overflow "AddressSanitizer: heap-buffer-overflow")
  sanitizer_check(lsan_reports_a_leak leak "LeakSanitizer: detected memory leaks")
endif()
if("undefined" IN_LIST COEVO_SANITIZERS)
  sanitizer_check(ubsan_reports_a_signed_overflow signed_overflow "runtime error: signed integer overflow")
endif()
if("thread" IN_LIST COEVO_SANITIZERS)
  sanitizer_check(tsan_reports_a_counter_behind_two_locks two_locks "ThreadSanitizer: data race")
  # The control: one lock, no report (TSan's exit code would fail it), the count exact.
  add_test(NAME sanitizers.tsan_sees_an_abseil_lock COMMAND sanitizer_canary one_lock)
  set_tests_properties(sanitizers.tsan_sees_an_abseil_lock PROPERTIES PASS_REGULAR_EXPRESSION "2000"
                       FAIL_REGULAR_EXPRESSION "ThreadSanitizer" LABELS sanitizers)
endif()
