# libFuzzer targets (COEVO_BUILD_FUZZ=ON, clang, with COEVO_SANITIZE=address,undefined): one per
# parser and one for decoded service requests through the handlers (docs/TESTING.md). Each runs
# with its committed corpus, tests/fuzz/corpus/TARGET/: scripts/sanitize.sh fuzzes each for a
# bounded time, and ctest runs every committed input once (fuzz.TARGET_corpus).
set(COEVO_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

# coevo_add_fuzzer(TARGET SOURCES... LIBS ...): coevo_fuzz_TARGET, over corpus/TARGET.
function(coevo_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(coevo_fuzz_${name} ${ARG_SOURCES})
  coevo_unit_tier_needs(coevo_fuzz_${name})
  target_include_directories(coevo_fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(coevo_fuzz_${name} PRIVATE ${ARG_LIBS})
  target_link_options(coevo_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz.${name}_corpus COMMAND coevo_fuzz_${name} -runs=0 ${COEVO_FUZZ_CORPUS}/${name})
  set_tests_properties(fuzz.${name}_corpus PROPERTIES TIMEOUT 300)
endfunction()

coevo_add_fuzzer(spec SOURCES spec_fuzzer.cc LIBS coevo_experiment coevo_io)
coevo_add_fuzzer(robot SOURCES robot_fuzzer.cc LIBS coevo_experiment coevo_io)
coevo_add_fuzzer(motion SOURCES motion_fuzzer.cc LIBS coevo_eval coevo_model coevo_io)
coevo_add_fuzzer(params SOURCES params_fuzzer.cc LIBS coevo_eval coevo_sim coevo_model coevo_io)
coevo_add_fuzzer(run_files SOURCES run_files_fuzzer.cc LIBS coevo_study coevo_io absl::strings)
coevo_add_fuzzer(tokens SOURCES tokens_fuzzer.cc LIBS coevo_api coevo_io)
coevo_add_fuzzer(service SOURCES service_fuzzer.cc LIBS coevo_api coevo_sqlite_store coevo_sim coevo_io)

# The seeds: `coevo_fuzz_corpus tests/fuzz/corpus` writes them; fuzz.corpus_is_generated checks
# that the committed ones are what it writes.
add_executable(coevo_fuzz_corpus make_corpus.cc)
coevo_unit_tier_needs(coevo_fuzz_corpus)
target_include_directories(coevo_fuzz_corpus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(coevo_fuzz_corpus PRIVATE coevo_api coevo_sqlite_store coevo_experiment coevo_eval coevo_sim coevo_model coevo_io)
add_test(NAME fuzz.corpus_is_generated
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/corpus_is_generated.sh $<TARGET_FILE:coevo_fuzz_corpus> ${COEVO_FUZZ_CORPUS})
