# Transport tests. Unit tests need no DDS traffic; the process tests start real roleswap-robot and
# roleswap-monitor processes on loopback, each test on its own DDS domain id (tests/test_domain.hpp).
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

# Security (docs/security.md): DDS Security teams and intruders, and the HMAC mode against an
# intruder process. Domain ids from tests/test_domain.hpp; credentials are made per test in a temporary directory.
add_executable(roleswap-test-intruder hmac_intruder.cpp)
target_link_libraries(roleswap-test-intruder PRIVATE roleswap::transport)
roleswap_warnings(roleswap-test-intruder)
add_executable(roleswap-test-impersonator impersonator.cpp)
target_link_libraries(roleswap-test-impersonator PRIVATE roleswap::transport)
roleswap_warnings(roleswap-test-impersonator)
roleswap_add_test(transport_security_tests SOURCES security_tests.cpp LIBS roleswap::transport)
target_compile_definitions(transport_security_tests PRIVATE
  ROLESWAP_ROBOT_PATH="$<TARGET_FILE:roleswap-robot>"
  ROLESWAP_MONITOR_PATH="$<TARGET_FILE:roleswap-monitor>"
  ROLESWAP_INTRUDER_PATH="$<TARGET_FILE:roleswap-test-intruder>"
  ROLESWAP_IMPERSONATOR_PATH="$<TARGET_FILE:roleswap-test-impersonator>"
  ROLESWAP_KEYS_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/make-team-keys.sh"
  ROLESWAP_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(transport_security_tests roleswap-robot roleswap-monitor roleswap-test-intruder
                 roleswap-test-impersonator)
