# Simulator tests. The whole suite stays well under a minute on one core.
roleswap_add_test(sim_world_tests SOURCES world_tests.cpp LIBS roleswap::sim)
roleswap_add_test(sim_match_tests SOURCES match_tests.cpp LIBS roleswap::sim)
target_compile_definitions(sim_match_tests PRIVATE ROLESWAP_SIM_CLI="$<TARGET_FILE:roleswap-sim>")
add_dependencies(sim_match_tests roleswap-sim)

find_package(PNG REQUIRED)
roleswap_add_test(sim_viewer_tests SOURCES viewer_tests.cpp LIBS PNG::PNG)
target_compile_definitions(sim_viewer_tests PRIVATE ROLESWAP_SIM_CLI="$<TARGET_FILE:roleswap-sim>")
add_dependencies(sim_viewer_tests roleswap-sim)

# Chaos matches: ChaosBus, monitor, the Hammerheads team, roleswap-sim --chaos/--matches.
roleswap_add_test(sim_chaos_tests SOURCES chaos_tests.cpp LIBS roleswap::sim_team)
target_compile_definitions(sim_chaos_tests PRIVATE ROLESWAP_SIM_CLI="$<TARGET_FILE:roleswap-sim>")
add_dependencies(sim_chaos_tests roleswap-sim)
