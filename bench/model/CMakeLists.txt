# Unique states per second and bytes per state of the explorer on one core, beside SPIN's rate on the
# independent Promela model (model/promela/roleswap.pml) measured in the same run.
roleswap_add_benchmark(roleswap-bench-model SOURCES model_bench.cpp LIBS roleswap::model)
target_compile_definitions(roleswap-bench-model PRIVATE ROLESWAP_PROMELA="${PROJECT_SOURCE_DIR}/model/promela/roleswap.pml")
