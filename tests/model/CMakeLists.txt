roleswap_add_test(model_checker_tests SOURCES checker_test.cpp LIBS roleswap::model)

# The command-line contract: exit codes, JSON fields, trace files, replay.
add_test(NAME model_cli_contract
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:roleswap-check> ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(model_cli_contract PROPERTIES LABELS model_cli TIMEOUT 120)
