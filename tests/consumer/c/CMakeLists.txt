# An outside C99 project (no C++ compiler enabled) that uses lol through its CMake package:
#   cmake -S tests/consumer/c -B <dir> -DCMAKE_PREFIX_PATH=<lol's prefix>
cmake_minimum_required(VERSION 3.18)
project(lol_consumer_c LANGUAGES C)

set(LOL_CONSUMER_VERSION "" CACHE STRING "The lol version to ask find_package for (empty: any)")
option(LOL_CONSUMER_STATIC "Also link liblol.a, which needs the C++ linker (enables CXX)" OFF)

find_package(lol ${LOL_CONSUMER_VERSION} CONFIG REQUIRED)
message(STATUS "lol ${lol_VERSION} from ${lol_DIR}")

enable_testing()

set(consumers lol_consumer_c)
add_executable(lol_consumer_c main.c)
target_link_libraries(lol_consumer_c PRIVATE lol::lol)

if(LOL_CONSUMER_STATIC)
  # liblol.a is C++: CMake links a C program with it through the C++ compiler.
  enable_language(CXX)
  add_executable(lol_consumer_c_static main.c)
  target_link_libraries(lol_consumer_c_static PRIVATE lol::lol_static)
  list(APPEND consumers lol_consumer_c_static)
endif()

foreach(consumer IN LISTS consumers)
  set_target_properties(${consumer} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_definitions(${consumer} PRIVATE LOL_CONSUMER_PACKAGE_VERSION="${lol_VERSION}")
  add_test(NAME ${consumer} COMMAND ${consumer})
endforeach()
