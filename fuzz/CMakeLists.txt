# roleswap::faults: the one fault model (loss, bursts, latency tails, duplication, reordering, link
# capacity, partitions, crashes, clock skew) shared by the fuzzer, the simulator and the DDS decorator.
# It depends on nothing but the protocol core.
add_library(roleswap_faults STATIC src/fault_model.cpp)
add_library(roleswap::faults ALIAS roleswap_faults)
set_target_properties(roleswap_faults PROPERTIES EXPORT_NAME faults POSITION_INDEPENDENT_CODE ON)
target_include_directories(roleswap_faults PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(roleswap_faults PUBLIC cxx_std_20)
target_link_libraries(roleswap_faults PUBLIC roleswap::protocol)
roleswap_warnings(roleswap_faults)
install(TARGETS roleswap_faults EXPORT roleswapTargets)
install(DIRECTORY include/roleswap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
