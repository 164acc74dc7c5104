# roleswap::cli: the shared command-line conventions (header-only, CLI11) of roleswap-check,
# roleswap-fuzz, roleswap-sim and the transport's programs. Not part of the protocol core.
add_library(roleswap_cli INTERFACE)
add_library(roleswap::cli ALIAS roleswap_cli)
target_include_directories(roleswap_cli INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(roleswap_cli PROPERTIES EXPORT_NAME cli)
target_compile_features(roleswap_cli INTERFACE cxx_std_17)
find_package(CLI11 QUIET CONFIG)  # Debian's libcli11-dev: the header alone is enough when no config
if(TARGET CLI11::CLI11)
  target_link_libraries(roleswap_cli INTERFACE CLI11::CLI11)
endif()
install(TARGETS roleswap_cli EXPORT roleswapTargets)
install(FILES include/roleswap/cli.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/roleswap)
