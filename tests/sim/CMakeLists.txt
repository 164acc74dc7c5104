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
if(TARGET roleswap::transport)
  target_compile_definitions(sim_chaos_tests PRIVATE ROLESWAP_SIM_DDS=1
                             ROLESWAP_ROBOT_PATH="$<TARGET_FILE:roleswap-robot>")
  add_dependencies(sim_chaos_tests roleswap-robot)  # `roleswap-robot keys` makes the test's credentials
endif()

# The experiment suite at its smallest scale (2 matches of 5 s per cell): the tables and plots of
# docs/experiments.md are made, and the hardened variant shows no exclusive-role breach.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME sim_experiments_smoke
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/sim/tools/experiments.py --scale ci --jobs 2
            --sim $<TARGET_FILE:roleswap-sim> --out ${CMAKE_CURRENT_BINARY_DIR}/experiments-ci.md
            --svg-dir ${CMAKE_CURRENT_BINARY_DIR}/experiments-ci-img --work ${CMAKE_CURRENT_BINARY_DIR}/experiments-ci)
  set_tests_properties(sim_experiments_smoke PROPERTIES TIMEOUT 300)
endif()
