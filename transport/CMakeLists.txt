# roleswap::transport: the protocol core on Cyclone DDS (C API, 0.10), plus the robot and monitor programs.
enable_language(C)  # the IDL compiler generates C
find_package(CycloneDDS REQUIRED)
find_package(nlohmann_json REQUIRED)

# The IDL types, generated once and compiled into one library (compiling the generated sources into
# several targets would compile them again for each). idlc_generate makes an INTERFACE library whose
# sources propagate to every consumer, so it is linked PRIVATE here and only its headers go public.
idlc_generate(TARGET roleswap_transport_idl_gen FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/roleswap_msgs.idl)
add_library(roleswap_transport_types STATIC)
target_link_libraries(roleswap_transport_types PRIVATE roleswap_transport_idl_gen PUBLIC CycloneDDS::ddsc)
target_include_directories(roleswap_transport_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(roleswap_transport_types PROPERTIES POSITION_INDEPENDENT_CODE ON LINKER_LANGUAGE C)

add_library(roleswap_transport
  src/dds.cpp src/names.cpp src/codec.cpp src/team.cpp src/driver.cpp src/monitor.cpp src/cli.cpp
  src/coordination.cpp src/security.cpp)
add_library(roleswap::transport ALIAS roleswap_transport)
target_include_directories(roleswap_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roleswap_transport
  PUBLIC roleswap::protocol roleswap::cli roleswap::faults roleswap_transport_types CycloneDDS::ddsc nlohmann_json::nlohmann_json)
roleswap_warnings(roleswap_transport)
# Cyclone's DDS Security plugins: Debian ships them in a private directory the loader does not
# search, so the security configuration names them by full path (security.hpp).
find_library(ROLESWAP_DDS_SECURITY_AUTH dds_security_auth
  HINTS ${CMAKE_LIBRARY_ARCHITECTURE} PATH_SUFFIXES libddsc0debian ${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian)
if(ROLESWAP_DDS_SECURITY_AUTH)
  get_filename_component(ROLESWAP_DDS_SECURITY_PLUGIN_DIR "${ROLESWAP_DDS_SECURITY_AUTH}" DIRECTORY)
  set_source_files_properties(src/security.cpp PROPERTIES
    COMPILE_DEFINITIONS "ROLESWAP_DDS_SECURITY_PLUGIN_DIR=\"${ROLESWAP_DDS_SECURITY_PLUGIN_DIR}\"")
else()
  message(WARNING "Cyclone DDS Security plugins not found: --secure relies on the loader's search path")
endif()

# `roleswap-robot keys`: team credentials made with OpenSSL's C API (libssl-dev), apart from the
# transport library so that its other users (the simulator) do not link OpenSSL.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
add_library(roleswap_transport_keys STATIC src/keys.cpp)
add_library(roleswap::transport_keys ALIAS roleswap_transport_keys)
target_link_libraries(roleswap_transport_keys PUBLIC roleswap::transport PRIVATE OpenSSL::Crypto)
roleswap_warnings(roleswap_transport_keys)

add_executable(roleswap-robot tools/robot_main.cpp)
target_link_libraries(roleswap-robot PRIVATE roleswap::transport roleswap::transport_keys)
roleswap_warnings(roleswap-robot)

add_executable(roleswap-monitor tools/monitor_main.cpp)
target_link_libraries(roleswap-monitor PRIVATE roleswap::transport)
roleswap_warnings(roleswap-monitor)
