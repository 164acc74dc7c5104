roleswap_add_test(model_checker_tests SOURCES checker_test.cpp LIBS roleswap::model)

# The command-line contract: exit codes, JSON fields, trace files, replay.
add_test(NAME model_cli_contract
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:roleswap-check> ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(model_cli_contract PROPERTIES LABELS model_cli TIMEOUT 120)

# Differential check against SPIN on an independent Promela model (skipped when spin is missing).
add_test(NAME model_spin_differential
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/spin_test.sh $<TARGET_FILE:roleswap-check>
          ${PROJECT_SOURCE_DIR}/model/promela/roleswap.pml ${CMAKE_CURRENT_BINARY_DIR}/spin)
set_tests_properties(model_spin_differential PROPERTIES LABELS model_spin TIMEOUT 300 SKIP_RETURN_CODE 77)

# The Lamport renaming against concrete numbers (tests/model/lamport_check.hpp).
roleswap_add_test(model_lamport_tests SOURCES lamport_test.cpp LIBS roleswap::model)
# ... and a search of bigger configurations than a test can afford (a tool, not a test).
add_executable(model_lamport_search lamport_search.cpp)
target_link_libraries(model_lamport_search PRIVATE roleswap::model)
roleswap_warnings(model_lamport_search)
