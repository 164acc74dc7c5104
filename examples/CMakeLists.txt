add_executable(roleswap-demo demo.cpp)
target_link_libraries(roleswap-demo PRIVATE roleswap::protocol)
roleswap_warnings(roleswap-demo)

add_executable(roleswap-udp-team udp_team.cpp)
target_link_libraries(roleswap-udp-team PRIVATE roleswap::protocol)
roleswap_warnings(roleswap-udp-team)
find_package(Threads REQUIRED)
target_link_libraries(roleswap-udp-team PRIVATE Threads::Threads)
