cmake_minimum_required(VERSION 3.18)

# One source for the version: the macros of include/lol/version.h.
file(STRINGS include/lol/version.h lol_version_lines REGEX "#define LOL_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(line IN LISTS lol_version_lines)
  if(line MATCHES "#define LOL_VERSION_(MAJOR|MINOR|PATCH) +([0-9]+)")
    set(lol_version_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  endif()
endforeach()

project(lol
  VERSION ${lol_version_MAJOR}.${lol_version_MINOR}.${lol_version_PATCH}
  DESCRIPTION "The Lieb-Robinson locality loss for diffusion world models"
  LANGUAGES C CXX)

string(COMPARE EQUAL "${CMAKE_SOURCE_DIR}" "${PROJECT_SOURCE_DIR}" lol_is_top_level)
option(LOL_BUILD_TESTS "Build lol's tests" ${lol_is_top_level})
option(LOL_BUILD_BENCHMARKS "Build lol's benchmarks" ${lol_is_top_level})
option(LOL_BUILD_EXAMPLES "Build lol's examples" ${lol_is_top_level})
option(LOL_SHARED "Build lol as a shared library" ON)
option(LOL_WERROR "Treat warnings in lol's own code as errors" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(LolWarnings)
include(GNUInstallDirs)

# Debian's xsimd config forgets find_dependency(xtl).
find_package(xtl REQUIRED)
find_package(xsimd 8.1 REQUIRED)
find_package(Threads REQUIRED)

# The kernels, compiled once per SIMD target. The library itself is built for baseline x86-64
# (never -march=native) and picks a target at run time (src/dispatch.cpp).
set(lol_targets scalar sse2)
set(lol_target_flags_scalar "")
set(lol_target_flags_sse2 "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  list(APPEND lol_targets avx2 avx512)
  set(lol_target_flags_avx2 -mavx2)
  set(lol_target_flags_avx512 -mavx512f)
else()
  message(FATAL_ERROR "lol's kernels are written for x86-64; ${CMAKE_SYSTEM_PROCESSOR} is not supported yet")
endif()

foreach(target IN LISTS lol_targets)
  add_library(lol_kernels_${target} OBJECT src/kernels/target_${target}.cpp)
  target_include_directories(lol_kernels_${target} PRIVATE src)
  target_compile_features(lol_kernels_${target} PRIVATE cxx_std_17)
  target_compile_options(lol_kernels_${target} PRIVATE ${lol_target_flags_${target}})
  target_link_libraries(lol_kernels_${target} PRIVATE xsimd)
  lol_own_code(lol_kernels_${target})
  if(target STREQUAL "avx512" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 warns inside its own avx512fintrin.h (_mm512_undefined_ps): a known false positive.
    target_compile_options(lol_kernels_${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  set_target_properties(lol_kernels_${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  list(APPEND lol_kernel_objects $<TARGET_OBJECTS:lol_kernels_${target}>)
endforeach()

if(LOL_SHARED)
  set(lol_library_type SHARED)
else()
  set(lol_library_type STATIC)
endif()

add_library(lol ${lol_library_type}
  src/check.cpp
  src/dilate.cpp
  src/dispatch.cpp
  src/edges.cpp
  src/error.cpp
  src/light_cone.cpp
  src/loss.cpp
  src/parallel.cpp
  src/pipeline.cpp
  src/static_mask.cpp
  src/transition.cpp
  src/workspace.cpp
  bindings/c/lol_c.cpp
  ${lol_kernel_objects})
add_library(lol::lol ALIAS lol)
target_compile_features(lol PUBLIC cxx_std_17)
target_include_directories(lol
  PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/bindings/c/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_link_libraries(lol PRIVATE Threads::Threads)
target_compile_definitions(lol PRIVATE LOL_BUILDING_LIBRARY)
lol_own_code(lol)
set_target_properties(lol PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME lol)

# lol/xtensor.hpp: xtensor adaptors over the C++ API (header-only; pulls in xtensor).
find_package(xtensor 0.24 REQUIRED)
if(TRUE)
  add_library(lol_xtensor INTERFACE)
  add_library(lol::xtensor ALIAS lol_xtensor)
  target_link_libraries(lol_xtensor INTERFACE lol xtensor)
endif()

if(LOL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(LOL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LOL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(LOL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

include(LolInstall)
