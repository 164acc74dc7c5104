# Transport tests. Unit tests need no DDS traffic; the process tests start real roleswap-robot and
# roleswap-monitor processes on loopback, each test on its own DDS domain id (100..119).
roleswap_add_test(transport_unit_tests SOURCES unit_tests.cpp LIBS roleswap::transport)
target_compile_definitions(transport_unit_tests PRIVATE
  ROLESWAP_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")

roleswap_add_test(transport_process_tests SOURCES process_tests.cpp LIBS roleswap::transport)
target_compile_definitions(transport_process_tests PRIVATE
  ROLESWAP_ROBOT_PATH="$<TARGET_FILE:roleswap-robot>"
  ROLESWAP_MONITOR_PATH="$<TARGET_FILE:roleswap-monitor>"
  ROLESWAP_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(transport_process_tests roleswap-robot roleswap-monitor)

roleswap_add_test(transport_in_process_tests SOURCES in_process_tests.cpp LIBS roleswap::transport)
target_compile_definitions(transport_in_process_tests PRIVATE
  ROLESWAP_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
