find_package(rapidcheck REQUIRED)

set(protocol_test_sources hardened_test.cpp paper_test.cpp wire_test.cpp properties_test.cpp state_test.cpp
  auth_test.cpp)

# The core promises C++17 and C++20: the same tests are built and run under both.
# rapidcheck prints its seed; replay a failure with RC_PARAMS="seed=<seed>".
set(property_runs "RC_PARAMS=max_success=400")
roleswap_add_test(protocol_tests SOURCES ${protocol_test_sources} LIBS roleswap::protocol rapidcheck
  ENVIRONMENT ${property_runs})
roleswap_add_test(protocol_tests_cxx17 SOURCES ${protocol_test_sources} LIBS roleswap::protocol rapidcheck
  ENVIRONMENT ${property_runs})
set_target_properties(protocol_tests_cxx17 PROPERTIES CXX_STANDARD 17)

# Every public header compiles on its own as C++17 with -Werror (built with `all`).
file(GLOB protocol_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/protocol/include/roleswap/*.hpp)
set(header_check_sources)
foreach(header IN LISTS protocol_headers)
  get_filename_component(name ${header} NAME_WE)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_check/${name}.cpp)
  file(GENERATE OUTPUT ${tu} CONTENT "#include \"roleswap/${name}.hpp\"\n")
  list(APPEND header_check_sources ${tu})
endforeach()
add_library(protocol_header_check OBJECT ${header_check_sources})
target_link_libraries(protocol_header_check PRIVATE roleswap::protocol)
set_target_properties(protocol_header_check PROPERTIES CXX_STANDARD 17 CXX_EXTENSIONS OFF)
target_compile_options(protocol_header_check PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)

# Install the package into a scratch prefix and build a consumer project against it.
add_test(NAME protocol_install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(protocol_install_consumer PROPERTIES LABELS protocol_install TIMEOUT 300)

# The examples run as tests: the demo's monitor must see no shared role for the hardened variant and
# the paper's double-forward moment for the paper's variants.
if(TARGET roleswap-demo)
  add_test(NAME example_demo_hardened COMMAND roleswap-demo hardened --lose-commit)
  set_tests_properties(example_demo_hardened PROPERTIES PASS_REGULAR_EXPRESSION "moments with a role held twice: 0\n")
  foreach(variant paper-resend paper-rollback)
    add_test(NAME example_demo_${variant} COMMAND roleswap-demo ${variant})
    set_tests_properties(example_demo_${variant} PROPERTIES PASS_REGULAR_EXPRESSION "moments with a role held twice: [1-9]")
  endforeach()
  add_test(NAME example_demo_bad_argument COMMAND roleswap-demo --no-such-flag)
  set_tests_properties(example_demo_bad_argument PROPERTIES WILL_FAIL TRUE)
endif()
if(TARGET roleswap-udp-team)
  add_test(NAME example_udp_team COMMAND roleswap-udp-team --port-base 47400 --swaps 4)
  set_tests_properties(example_udp_team PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION "swaps committed: [1-9]")
endif()
