# Simulator tests. The whole suite stays well under a minute on one core.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
roleswap_add_test(sim_world_tests SOURCES world_tests.cpp LIBS roleswap::sim)
roleswap_add_test(sim_match_tests SOURCES match_tests.cpp LIBS roleswap::sim)
