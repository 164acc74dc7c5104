# roleswap::protocol: the header-only, I/O-free state-machine core. Standard library only, C++17.
add_library(roleswap_protocol INTERFACE)
add_library(roleswap::protocol ALIAS roleswap_protocol)
set_target_properties(roleswap_protocol PROPERTIES EXPORT_NAME protocol)
target_compile_features(roleswap_protocol INTERFACE cxx_std_17)
target_include_directories(roleswap_protocol INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS roleswap_protocol EXPORT roleswapTargets)
install(DIRECTORY include/roleswap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
