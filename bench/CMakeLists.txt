find_package(benchmark REQUIRED)

# roleswap_add_benchmark(name SOURCES ... LIBS ...)
function(roleswap_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  roleswap_warnings(${name})
endfunction()

roleswap_add_benchmark(roleswap-bench-protocol SOURCES protocol_bench.cpp LIBS roleswap::protocol)
foreach(component IN LISTS ROLESWAP_COMPONENTS)
  string(TOUPPER ${component} upper)
  if(ROLESWAP_BUILD_${upper} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt
     AND EXISTS ${PROJECT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
