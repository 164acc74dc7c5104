# roleswap::sim: the ODE simulator (physics, sensing, referee, matches, recordings) and roleswap-sim.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 QUIET CONFIG)

# The replay viewer is compiled in, so that roleswap-sim can write a self-contained page.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.html)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer.html VIEWER_HTML)
configure_file(src/viewer_template.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_template.cpp @ONLY)

add_library(roleswap_sim
  src/world.cpp
  src/controller.cpp
  src/teams.cpp
  src/match.cpp
  src/recorder.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_template.cpp)
add_library(roleswap::sim ALIAS roleswap_sim)
set_target_properties(roleswap_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(roleswap_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(roleswap_sim PUBLIC roleswap::protocol nlohmann_json::nlohmann_json PRIVATE PkgConfig::ODE)
target_compile_features(roleswap_sim PUBLIC cxx_std_20)
roleswap_warnings(roleswap_sim)

# The Hammerheads team (real behaviours and protocol), the chaos network on the shared fault model,
# and the invariant monitor: roleswap::sim_team, on top of roleswap::sim.
add_library(roleswap_sim_team
  src/chaos_bus.cpp
  src/monitor.cpp
  src/hammerheads_team.cpp)
add_library(roleswap::sim_team ALIAS roleswap_sim_team)
set_target_properties(roleswap_sim_team PROPERTIES EXPORT_NAME sim_team)
target_link_libraries(roleswap_sim_team PUBLIC roleswap::sim roleswap::behaviours roleswap::faults)
roleswap_warnings(roleswap_sim_team)

add_executable(roleswap-sim tools/roleswap_sim_main.cpp tools/campaign.cpp)
target_link_libraries(roleswap-sim PRIVATE roleswap::sim roleswap::sim_team)
# The DDS mode (protocol messages over real Cyclone DDS on loopback) when the transport is built.
if(TARGET roleswap::transport)
  target_sources(roleswap-sim PRIVATE src/dds_bus.cpp)
  target_link_libraries(roleswap-sim PRIVATE roleswap::transport)
  target_compile_definitions(roleswap-sim PRIVATE ROLESWAP_SIM_DDS=1)
endif()
target_link_libraries(roleswap-sim PRIVATE roleswap::cli)
roleswap_warnings(roleswap-sim)

install(TARGETS roleswap_sim roleswap_sim_team roleswap-sim EXPORT roleswapTargets)
install(DIRECTORY include/roleswap/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/roleswap)
