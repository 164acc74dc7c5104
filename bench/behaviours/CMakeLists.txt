roleswap_add_benchmark(roleswap-bench-behaviours SOURCES behaviours_bench.cpp LIBS roleswap::behaviours)
