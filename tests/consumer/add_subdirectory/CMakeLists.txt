# An outside project that builds lol from source as a subdirectory (no install): lol builds only
# the library (its tests, examples and benchmarks are off when it is not the top-level project)
# and installs nothing.
#   cmake -S tests/consumer/add_subdirectory -B <dir> -DLOL_SOURCE_DIR=<lol's source tree>
cmake_minimum_required(VERSION 3.18)
project(lol_consumer_add_subdirectory LANGUAGES C CXX)

set(LOL_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../.." CACHE PATH "lol's source tree")
add_subdirectory(${LOL_SOURCE_DIR} lol)
get_target_property(lol_version lol::lol VERSION)
message(STATUS "lol ${lol_version} from ${LOL_SOURCE_DIR}")

enable_testing()

add_executable(lol_consumer ../cxx/main.cpp)
target_link_libraries(lol_consumer PRIVATE lol::lol)

add_executable(lol_consumer_static ../cxx/main.cpp)
target_link_libraries(lol_consumer_static PRIVATE lol::lol_static)

add_executable(lol_consumer_c ../c/main.c)
target_link_libraries(lol_consumer_c PRIVATE lol::lol)
set_target_properties(lol_consumer_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)

foreach(consumer lol_consumer lol_consumer_static lol_consumer_c)
  target_compile_definitions(${consumer} PRIVATE LOL_CONSUMER_PACKAGE_VERSION="${lol_version}")
  add_test(NAME ${consumer} COMMAND ${consumer})
endforeach()
