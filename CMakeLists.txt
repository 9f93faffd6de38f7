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
option(LOL_INSTALL "Generate lol's install rules, CMake package, pkg-config file and CPack package"
       ${lol_is_top_level})
option(LOL_WERROR "Treat warnings in lol's own code as errors" ${lol_is_top_level})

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

# Everything that goes into the library is compiled once, position-independent and with hidden
# visibility (only what lol/export.h's LOL_API marks is exported), and linked into both liblol.so
# and liblol.a. The linker script src/lol.map keeps out of the dynamic symbol table what the
# compiler cannot hide: the implicit std:: template instantiations, which libstdc++ declares
# default-visible whatever -fvisibility says (docs/packaging.md, "Symbols").
function(lol_library_objects target)
  lol_own_code(${target})
  target_compile_features(${target} PRIVATE cxx_std_17)
  target_compile_definitions(${target} PRIVATE LOL_BUILDING_LIBRARY)
  set_target_properties(${target} PROPERTIES
    POSITION_INDEPENDENT_CODE ON
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endfunction()

foreach(target IN LISTS lol_targets)
  add_library(lol_kernels_${target} OBJECT src/kernels/target_${target}.cpp)
  target_include_directories(lol_kernels_${target} PRIVATE src)
  target_compile_options(lol_kernels_${target} PRIVATE ${lol_target_flags_${target}})
  target_link_libraries(lol_kernels_${target} PRIVATE xsimd)
  lol_library_objects(lol_kernels_${target})
  if(target STREQUAL "avx512" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 warns inside its own avx512fintrin.h (the self-initialised _mm512_undefined_* that
    # unmasked intrinsics pass as their merge source): a known false positive (GCC PR 105593).
    target_compile_options(lol_kernels_${target} PRIVATE -Wno-maybe-uninitialized
                                                          -Wno-uninitialized)
  endif()
  list(APPEND lol_objects $<TARGET_OBJECTS:lol_kernels_${target}>)
endforeach()

add_library(lol_core OBJECT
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
  bindings/c/lol_c.cpp)
target_include_directories(lol_core PRIVATE include bindings/c/include src)
target_link_libraries(lol_core PRIVATE Threads::Threads)
lol_library_objects(lol_core)
list(APPEND lol_objects $<TARGET_OBJECTS:lol_core>)

# SONAME: liblol.so.MAJOR.MINOR while MAJOR is 0 (every 0.x minor release may break the ABI),
# liblol.so.MAJOR from 1.0 on (docs/packaging.md, "Versions and the SONAME").
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(lol_soversion ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
else()
  set(lol_soversion ${PROJECT_VERSION_MAJOR})
endif()

# lol::lol is the shared library, lol::lol_static the static one (liblol.a), from the same objects.
add_library(lol SHARED ${lol_objects})
add_library(lol_static STATIC ${lol_objects})
foreach(library lol lol_static)
  target_compile_features(${library} PUBLIC cxx_std_17)
  target_include_directories(${library} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/bindings/c/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # Exported as $<LINK_ONLY:Threads::Threads> by liblol.a: lolConfig.cmake finds Threads.
  target_link_libraries(${library} PRIVATE Threads::Threads)
endforeach()
add_library(lol::lol ALIAS lol)
add_library(lol::lol_static ALIAS lol_static)
set_target_properties(lol PROPERTIES
  VERSION ${PROJECT_VERSION}
  SOVERSION ${lol_soversion}
  EXPORT_NAME lol
  LINK_DEPENDS ${PROJECT_SOURCE_DIR}/src/lol.map)
target_link_options(lol PRIVATE "LINKER:--version-script=${PROJECT_SOURCE_DIR}/src/lol.map")
if(lol_sanitize_flags)
  # A sanitized liblol.so leaves the sanitizer's runtime to the executable (clang links it only
  # there), so its symbols are undefined here.
  lol_sanitize(lol)
else()
  target_link_options(lol PRIVATE "LINKER:--no-undefined")
endif()
set_target_properties(lol_static PROPERTIES OUTPUT_NAME lol EXPORT_NAME lol_static)

# lol/xtensor.hpp: xtensor adaptors over the C++ API (header-only; pulls in xtensor). Built, and
# installed as the package's component "xtensor", when xtensor is found.
set(lol_xtensor_min_version 0.24)
find_package(xtensor ${lol_xtensor_min_version} QUIET)
if(xtensor_FOUND)
  add_library(lol_xtensor INTERFACE)
  add_library(lol::xtensor ALIAS lol_xtensor)
  target_link_libraries(lol_xtensor INTERFACE lol xtensor)
  set_target_properties(lol_xtensor PROPERTIES EXPORT_NAME xtensor)
else()
  message(STATUS "lol: xtensor >= ${lol_xtensor_min_version} not found, so no lol::xtensor")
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

if(LOL_INSTALL)
  include(LolInstall)
endif()
