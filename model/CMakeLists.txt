# roleswap::model: the cluster/step definition and the explicit-state explorer (header-only templates,
# so that test mutants of the core plug in), and the roleswap-check command-line tool.
find_package(absl REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(tomlplusplus REQUIRED)  # roleswap-check's TOML configuration files
find_package(TBB REQUIRED)  # the breadth-first search's parallel expansion (--workers)

add_library(roleswap_model INTERFACE)
add_library(roleswap::model ALIAS roleswap_model)
target_include_directories(roleswap_model INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(roleswap_model INTERFACE cxx_std_20)
target_link_libraries(roleswap_model INTERFACE roleswap::protocol absl::flat_hash_set absl::flat_hash_map TBB::tbb
  PkgConfig::XXHASH nlohmann_json::nlohmann_json)

add_executable(roleswap-check src/roleswap_check.cpp)
target_link_libraries(roleswap-check PRIVATE roleswap::model roleswap::cli tomlplusplus::tomlplusplus)
roleswap_warnings(roleswap-check)
