# A project outside the roleswap tree that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.22)
project(roleswap_consumer LANGUAGES CXX)
find_package(roleswap 0.1 REQUIRED)
add_executable(consumer main.cpp)
set_target_properties(consumer PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_link_libraries(consumer PRIVATE roleswap::protocol)
