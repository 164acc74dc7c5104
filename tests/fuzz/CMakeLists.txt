roleswap_add_test(fuzz_fault_model_tests SOURCES fault_model_test.cpp LIBS roleswap::faults)
