cmake_minimum_required(VERSION 3.22)
project(roleswap VERSION 0.1.0 DESCRIPTION "Provably safe dynamic role assignment for robot teams" LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(ROLESWAP_BUILD_TESTS "Build the test suite (GoogleTest, rapidcheck)" ON)
option(ROLESWAP_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ROLESWAP_BUILD_EXAMPLES "Build the examples" ON)
option(ROLESWAP_WERROR "Treat warnings as errors" OFF)
set(ROLESWAP_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")

# Everything but the protocol core may use C++20; the core itself is tested as C++17 and C++20.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(cmake/RoleswapWarnings.cmake)
if(ROLESWAP_SANITIZE)
  add_compile_options(-fsanitize=${ROLESWAP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ROLESWAP_SANITIZE})
endif()

if(ROLESWAP_BUILD_TESTS)
  enable_testing()
  # DDS tests use domain ids ROLESWAP_TEST_DOMAIN_BASE + 1..23. Two build trees on one host (two
  # checkouts, a helper's worktree, CI) get different bases from their paths, so their teams do not
  # meet; set ROLESWAP_TEST_DOMAIN_SLOT (0..8) to choose one. Ids stay below 230 (Cyclone's port range).
  if(NOT DEFINED ROLESWAP_TEST_DOMAIN_SLOT)
    string(MD5 path_hash "${CMAKE_BINARY_DIR}")
    string(SUBSTRING "${path_hash}" 0 4 path_hash)
    math(EXPR slot "0x${path_hash} % 9")
    set(ROLESWAP_TEST_DOMAIN_SLOT ${slot} CACHE STRING "Slot (0..8) of this build tree's DDS test domain ids")
  endif()
  if(NOT ROLESWAP_TEST_DOMAIN_SLOT MATCHES "^[0-8]$")
    message(FATAL_ERROR "ROLESWAP_TEST_DOMAIN_SLOT must be 0..8")
  endif()
  math(EXPR ROLESWAP_TEST_DOMAIN_BASE "${ROLESWAP_TEST_DOMAIN_SLOT} * 24")
  message(STATUS "roleswap: DDS test domain ids ${ROLESWAP_TEST_DOMAIN_BASE} + 1..23")
endif()

add_subdirectory(protocol)
add_subdirectory(cli)

# Each component is optional and only built when its folder exists and its option is on.
set(ROLESWAP_COMPONENTS model fuzz transport behaviours sim)
foreach(component IN LISTS ROLESWAP_COMPONENTS)
  string(TOUPPER ${component} upper)
  option(ROLESWAP_BUILD_${upper} "Build the ${component} component" ON)
  if(ROLESWAP_BUILD_${upper} AND EXISTS ${PROJECT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()

if(ROLESWAP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ROLESWAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ROLESWAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Package configuration so that other projects can find_package(roleswap).
install(EXPORT roleswapTargets NAMESPACE roleswap:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roleswap)
configure_package_config_file(cmake/roleswapConfig.cmake.in ${PROJECT_BINARY_DIR}/roleswapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roleswap)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/roleswapConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/roleswapConfig.cmake ${PROJECT_BINARY_DIR}/roleswapConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/roleswap)
