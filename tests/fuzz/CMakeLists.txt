roleswap_add_test(fuzz_fault_model_tests SOURCES fault_model_test.cpp LIBS roleswap::faults)
# The libFuzzer harnesses over their seed corpus, with any compiler (crashes and broken invariants abort).
foreach(h IN LISTS ROLESWAP_FUZZ_HARNESSES)
  add_test(NAME fuzz_corpus_${h} COMMAND roleswap-fuzz-corpus-${h} ${ROLESWAP_FUZZ_CORPUS}/${h})
endforeach()
# Inputs that once broke something (see each file's name and docs/fuzzing.md).
add_test(NAME fuzz_regressions_node COMMAND roleswap-fuzz-corpus-node ${ROLESWAP_FUZZ_CORPUS}/../regressions)
