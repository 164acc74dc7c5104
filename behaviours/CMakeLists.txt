# roleswap::behaviours: the soccer behaviours (motor schemas, roles, coordination, swap policies).
# Depends only on the protocol core and Eigen: the same controller runs on a robot or in a simulator.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(roleswap_behaviours STATIC
  src/controller.cpp
  src/coordination.cpp
  src/drive.cpp
  src/hungarian.cpp
  src/localiser.cpp
  src/params.cpp
  src/policy.cpp
  src/schemas.cpp
  src/world_model.cpp)
add_library(roleswap::behaviours ALIAS roleswap_behaviours)
set_target_properties(roleswap_behaviours PROPERTIES EXPORT_NAME behaviours POSITION_INDEPENDENT_CODE ON)
target_compile_features(roleswap_behaviours PUBLIC cxx_std_20)
target_include_directories(roleswap_behaviours PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(roleswap_behaviours PUBLIC roleswap::protocol Eigen3::Eigen)
roleswap_warnings(roleswap_behaviours)
install(TARGETS roleswap_behaviours EXPORT roleswapTargets)
install(DIRECTORY include/roleswap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
