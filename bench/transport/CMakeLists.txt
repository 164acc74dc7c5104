# roleswap-bench-transport: swap latency over DDS beside the DDS round-trip time (a plain program,
# not a Google Benchmark: it orchestrates processes).
add_executable(roleswap-bench-transport transport_bench.cpp)
target_link_libraries(roleswap-bench-transport PRIVATE roleswap::transport)
target_compile_definitions(roleswap-bench-transport PRIVATE
  ROLESWAP_ROBOT_PATH="$<TARGET_FILE:roleswap-robot>"
  ROLESWAP_LOOPBACK_XML="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
add_dependencies(roleswap-bench-transport roleswap-robot)
roleswap_warnings(roleswap-bench-transport)
