find_package(GTest REQUIRED)
include(GoogleTest)

# roleswap_add_test(name SOURCES ... LIBS ... [ENVIRONMENT VAR=value ...]): one GoogleTest binary
# registered with CTest.
function(roleswap_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  roleswap_warnings(${name})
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
