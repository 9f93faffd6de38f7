# An outside C++ project that uses lol through its CMake package (tests/packaging runs it against
# an install, the build tree and the .deb):
#   cmake -S tests/consumer/cxx -B <dir> -DCMAKE_PREFIX_PATH=<lol's prefix>
cmake_minimum_required(VERSION 3.18)
project(lol_consumer_cxx LANGUAGES CXX)

set(LOL_CONSUMER_VERSION "" CACHE STRING "The lol version to ask find_package for (empty: any)")
option(LOL_CONSUMER_XTENSOR "Also use the package's component xtensor (lol::xtensor)" ON)

if(LOL_CONSUMER_XTENSOR)
  find_package(lol ${LOL_CONSUMER_VERSION} CONFIG REQUIRED COMPONENTS xtensor)
else()
  find_package(lol ${LOL_CONSUMER_VERSION} CONFIG REQUIRED)
endif()
message(STATUS "lol ${lol_VERSION} from ${lol_DIR}")

enable_testing()

add_executable(lol_consumer main.cpp)
target_link_libraries(lol_consumer PRIVATE lol::lol)

add_executable(lol_consumer_static main.cpp)
target_link_libraries(lol_consumer_static PRIVATE lol::lol_static)

set(consumers lol_consumer lol_consumer_static)
if(LOL_CONSUMER_XTENSOR)
  add_executable(lol_consumer_xtensor xtensor.cpp)
  target_link_libraries(lol_consumer_xtensor PRIVATE lol::xtensor)
  list(APPEND consumers lol_consumer_xtensor)
endif()

foreach(consumer IN LISTS consumers)
  # The version the package file announced, compared at run time with the headers' and library's.
  target_compile_definitions(${consumer} PRIVATE LOL_CONSUMER_PACKAGE_VERSION="${lol_VERSION}")
  add_test(NAME ${consumer} COMMAND ${consumer})
endforeach()
