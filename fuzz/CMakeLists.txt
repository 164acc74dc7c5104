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

# ---- coverage-guided fuzzing harnesses ----------------------------------------------------------
# The harnesses always build with a plain main() that replays files (the corpus runs as a test with
# any compiler); with ROLESWAP_BUILD_LIBFUZZER (clang only) they also build as libFuzzer binaries.
option(ROLESWAP_BUILD_LIBFUZZER "Build the libFuzzer harnesses (clang: CC=clang CXX=clang++)" OFF)
set(ROLESWAP_FUZZ_HARNESSES wire node CACHE INTERNAL "libFuzzer harnesses")
set(ROLESWAP_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus CACHE INTERNAL "seed corpus of the harnesses")
foreach(h IN LISTS ROLESWAP_FUZZ_HARNESSES)
  add_executable(roleswap-fuzz-corpus-${h} libfuzzer/${h}_fuzzer.cpp libfuzzer/corpus_main.cpp)
  target_link_libraries(roleswap-fuzz-corpus-${h} PRIVATE roleswap::protocol)
  target_compile_features(roleswap-fuzz-corpus-${h} PRIVATE cxx_std_20)
  roleswap_warnings(roleswap-fuzz-corpus-${h})
endforeach()
add_executable(roleswap-fuzz-make-corpus libfuzzer/make_corpus.cpp)
target_link_libraries(roleswap-fuzz-make-corpus PRIVATE roleswap::protocol)
roleswap_warnings(roleswap-fuzz-make-corpus)

if(ROLESWAP_BUILD_LIBFUZZER)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ROLESWAP_BUILD_LIBFUZZER needs clang: configure a separate build directory with CC=clang CXX=clang++")
  endif()
  foreach(h IN LISTS ROLESWAP_FUZZ_HARNESSES)
    add_executable(roleswap-libfuzzer-${h} libfuzzer/${h}_fuzzer.cpp)
    target_link_libraries(roleswap-libfuzzer-${h} PRIVATE roleswap::protocol)
    target_compile_features(roleswap-libfuzzer-${h} PRIVATE cxx_std_20)
    target_compile_options(roleswap-libfuzzer-${h} PRIVATE -fsanitize=fuzzer,address,undefined
      -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
    target_link_options(roleswap-libfuzzer-${h} PRIVATE -fsanitize=fuzzer,address,undefined)
    roleswap_warnings(roleswap-libfuzzer-${h})
  endforeach()
endif()

# ---- the chaos fuzzer -----------------------------------------------------------------------------
# A scheduler over the explorer's step code (model/step.hpp) and properties, so it needs roleswap::model
# (the libFuzzer script builds the harnesses above without it).
if(NOT TARGET roleswap::model)
  message(STATUS "roleswap: the chaos fuzzer (roleswap::fuzz, roleswap-fuzz) needs ROLESWAP_BUILD_MODEL=ON; skipped")
  return()
endif()
find_package(nlohmann_json REQUIRED)
add_library(roleswap_fuzz STATIC src/engine.cpp src/report.cpp)
add_library(roleswap::fuzz ALIAS roleswap_fuzz)
target_link_libraries(roleswap_fuzz PUBLIC roleswap::faults roleswap::model nlohmann_json::nlohmann_json)
# The fuzzer runs the core with its fault points live (fault_points.hpp); every target that links
# roleswap::fuzz compiles Node the same way. Nothing else defines this: normal builds compile them out.
target_compile_definitions(roleswap_fuzz PUBLIC ROLESWAP_FAULT_POINTS)
roleswap_warnings(roleswap_fuzz)
add_executable(roleswap-fuzz src/roleswap_fuzz.cpp)
target_link_libraries(roleswap-fuzz PRIVATE roleswap::fuzz roleswap::cli)
roleswap_warnings(roleswap-fuzz)
install(TARGETS roleswap-fuzz)
