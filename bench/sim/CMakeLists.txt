roleswap_add_benchmark(roleswap-bench-sim SOURCES sim_bench.cpp LIBS roleswap::sim)
