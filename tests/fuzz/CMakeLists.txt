roleswap_add_test(fuzz_fault_model_tests SOURCES fault_model_test.cpp LIBS roleswap::faults)
# The libFuzzer harnesses over their seed corpus, with any compiler (crashes and broken invariants abort).
foreach(h IN LISTS ROLESWAP_FUZZ_HARNESSES)
  add_test(NAME fuzz_corpus_${h} COMMAND roleswap-fuzz-corpus-${h} ${ROLESWAP_FUZZ_CORPUS}/${h})
endforeach()
# Inputs that once broke something (see each file's name and docs/fuzzing.md).
add_test(NAME fuzz_regressions_node COMMAND roleswap-fuzz-corpus-node ${ROLESWAP_FUZZ_CORPUS}/../regressions)
if(NOT TARGET roleswap::fuzz)
  return()  # the chaos fuzzer needs roleswap::model (fuzz/CMakeLists.txt)
endif()
roleswap_add_test(fuzz_engine_tests SOURCES engine_test.cpp LIBS roleswap::fuzz)
# The mutant tests' settings are reproduced through the command line too.
target_compile_definitions(fuzz_engine_tests PRIVATE ROLESWAP_FUZZ_CLI="$<TARGET_FILE:roleswap-fuzz>")
add_dependencies(fuzz_engine_tests roleswap-fuzz)
# Every recorded fuzz run is a path of the explorer with the same states and verdicts.
roleswap_add_test(fuzz_differential_tests SOURCES differential_test.cpp LIBS roleswap::fuzz)
# The explorer's mutants (tests/model/mutants.hpp), once the model component is in the tree.
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/model/mutants.hpp)
  target_include_directories(fuzz_engine_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/model)
  target_include_directories(fuzz_differential_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/model)
endif()
# The explorer's counterexamples replay in roleswap-fuzz (the same step code both ways).
if(TARGET roleswap-check)
  add_test(NAME fuzz_explorer_replays
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/explorer_replay_test.sh $<TARGET_FILE:roleswap-check>
            $<TARGET_FILE:roleswap-fuzz> ${CMAKE_CURRENT_BINARY_DIR}/explorer-replays)
  set_tests_properties(fuzz_explorer_replays PROPERTIES LABELS fuzz TIMEOUT 120)
endif()
