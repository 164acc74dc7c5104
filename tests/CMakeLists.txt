find_package(GTest REQUIRED)
include(GoogleTest)

# roleswap_add_test(name SOURCES ... LIBS ... [ENVIRONMENT VAR=value ...]): one GoogleTest binary
# registered with CTest.
function(roleswap_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  roleswap_warnings(${name})
  # tests/test_domain.hpp: this build tree's DDS test domain ids (root CMakeLists.txt)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_definitions(${name} PRIVATE ROLESWAP_TEST_DOMAIN_BASE=${ROLESWAP_TEST_DOMAIN_BASE})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name} ENVIRONMENT "${ARG_ENVIRONMENT}")
endfunction()

add_subdirectory(protocol)
foreach(component IN LISTS ROLESWAP_COMPONENTS)
  string(TOUPPER ${component} upper)
  if(ROLESWAP_BUILD_${upper} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt
     AND EXISTS ${PROJECT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
