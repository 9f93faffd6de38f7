find_package(GTest REQUIRED)

add_executable(lol_tests
  test_c_api.cpp
  test_concurrency.cpp
  test_dilate.cpp
  test_edges.cpp
  test_estimators_c_api.cpp
  test_fuzz_findings.cpp
  test_light_cone.cpp
  test_limits.cpp
  test_loss.cpp
  test_pipeline.cpp
  test_properties.cpp
  test_simd.cpp
  test_static_mask.cpp
  test_xtensor.cpp)
target_include_directories(lol_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(lol_tests PRIVATE lol::lol lol::xtensor GTest::gtest GTest::gtest_main)
lol_own_code(lol_tests)

# The whole suite once per SIMD target: LOL_SIMD forces the target (capped at what the CPU has;
# tests/test_simd.cpp skips a target this CPU lacks), and every kernel is compared with the
# scalar reference written in the tests.
foreach(target scalar sse2 avx2 avx512)
  add_test(NAME lol_tests.${target} COMMAND lol_tests)
  set_tests_properties(lol_tests.${target} PROPERTIES ENVIRONMENT "LOL_SIMD=${target}")
endforeach()

# No heap allocation in steady state (its own executable: it replaces operator new).
add_executable(lol_allocation_tests test_allocations.cpp)
target_link_libraries(lol_allocation_tests PRIVATE lol::lol GTest::gtest GTest::gtest_main)
lol_own_code(lol_allocation_tests)
add_test(NAME allocation_tests COMMAND lol_allocation_tests)

# num_threads = 0 counts the affinity mask (its own executable: the count is kept per process).
add_executable(lol_affinity_tests test_affinity.cpp)
target_link_libraries(lol_affinity_tests PRIVATE lol::lol GTest::gtest GTest::gtest_main)
lol_own_code(lol_affinity_tests)
add_test(NAME affinity_tests COMMAND lol_affinity_tests)

# The C ABI when allocations fail: operator new replaced by one that fails on demand. One process
# per test, so that lol's pools start empty in each.
add_executable(lol_oom_tests test_out_of_memory.cpp)
target_link_libraries(lol_oom_tests PRIVATE lol::lol GTest::gtest GTest::gtest_main)
lol_own_code(lol_oom_tests)
include(GoogleTest)
gtest_discover_tests(lol_oom_tests TEST_PREFIX oom. DISCOVERY_MODE PRE_TEST)

# Elementwise results are the same bits on every target: each target writes its results, then
# each file is compared with the scalar target's.
add_executable(lol_cross_target cross_target.cpp)
target_link_libraries(lol_cross_target PRIVATE lol::lol)
lol_own_code(lol_cross_target)
foreach(target scalar sse2 avx2 avx512)
  add_test(NAME cross_target.write.${target}
           COMMAND lol_cross_target ${CMAKE_CURRENT_BINARY_DIR}/cross_target_${target}.bin)
  set_tests_properties(cross_target.write.${target} PROPERTIES
    ENVIRONMENT "LOL_SIMD=${target}" FIXTURES_SETUP cross_target_files)
endforeach()
foreach(target sse2 avx2 avx512)
  add_test(NAME cross_target.same_bits.${target}
           COMMAND ${CMAKE_COMMAND} -E compare_files
                   ${CMAKE_CURRENT_BINARY_DIR}/cross_target_scalar.bin
                   ${CMAKE_CURRENT_BINARY_DIR}/cross_target_${target}.bin)
  set_tests_properties(cross_target.same_bits.${target} PROPERTIES
    FIXTURES_REQUIRED cross_target_files)
endforeach()

# A -march=native build gives every target's file the host's instruction sets: each target's
# kernels must still compile, using their own vectors only (edges_kernels.inl's AVX-512 code once
# broke the others there). -mavx512f stands in for the host's flags; xsimd is in the compiler's
# own include path (Debian's libxsimd-dev).
foreach(target scalar sse2 avx2)
  add_test(NAME kernels.compile_with_avx512_flags.${target}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -mavx512f -DLOL_BUILDING_LIBRARY
                   -I${PROJECT_SOURCE_DIR}/src -I${PROJECT_SOURCE_DIR}/include
                   ${PROJECT_SOURCE_DIR}/src/kernels/target_${target}.cpp)
endforeach()

# The C99 example: the header stays valid C, and a C caller links and runs; and under valgrind's
# memcheck, clean (no invalid access, no uninitialised read, no leak), in builds without
# sanitizers (which valgrind cannot run).
add_test(NAME c_example COMMAND lol_c_example)
find_program(LOL_VALGRIND valgrind)
if(LOL_VALGRIND AND NOT LOL_SANITIZE AND NOT LOL_BUILD_FUZZERS)
  add_test(NAME c_example.valgrind
           COMMAND ${LOL_VALGRIND} --error-exitcode=1 --leak-check=full
                   --errors-for-leak-kinds=definite,indirect,possible
                   --suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/valgrind.supp
                   $<TARGET_FILE:lol_c_example>)
endif()
add_test(NAME synthetic_pair_example COMMAND lol_synthetic_pair)
add_test(NAME estimate_light_cones_example COMMAND lol_estimate_light_cones)

# The reference trainer's pieces.
find_package(nlohmann_json 3 REQUIRED)
find_package(PNG REQUIRED)
add_executable(lol_trainer_tests
  trainer/test_breakout.cpp
  trainer/test_edm.cpp
  trainer/test_network.cpp)
target_link_libraries(lol_trainer_tests PRIVATE lol_trainer_core PNG::PNG GTest::gtest GTest::gtest_main)
lol_own_code(lol_trainer_tests)
add_test(NAME trainer_tests COMMAND lol_trainer_tests)

# A --quick run of the reference trainer writes a well-formed report (2 lambdas x 1 seed).
add_executable(lol_check_report trainer/check_report.cpp)
target_link_libraries(lol_check_report PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(lol_check_report PRIVATE cxx_std_17)
lol_own_code(lol_check_report)
# Under sanitizers the quick run trains 10 steps instead of 150 (every step is the same code; 150
# take 4.5 minutes under ASan on 2 cores), so the whole pipeline and the report still run.
set(lol_quick_steps)
if(LOL_SANITIZE)
  set(lol_quick_steps --steps 10)
endif()
add_test(NAME trainer_quick_run
         COMMAND lol_reference_trainer --quick ${lol_quick_steps}
                 --out ${CMAKE_CURRENT_BINARY_DIR}/quick_report)
set_tests_properties(trainer_quick_run PROPERTIES FIXTURES_SETUP quick_report TIMEOUT 300)
add_test(NAME trainer_quick_report
         COMMAND lol_check_report ${CMAKE_CURRENT_BINARY_DIR}/quick_report 2)
set_tests_properties(trainer_quick_report PROPERTIES FIXTURES_REQUIRED quick_report)

# LeakSanitizer: fontconfig (loaded by the trainer's plots) never frees its caches.
if(LOL_SANITIZE MATCHES "address")
  set_property(TEST trainer_tests trainer_quick_run APPEND PROPERTY ENVIRONMENT
               "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/lsan.supp")
endif()

# Packaging: the symbol table and SONAME, the install, outside projects against it, the .deb.
# Not in sanitizer builds: what they test is the distributed library, never a sanitized one (and
# outside projects would have to link the sanitizer's runtime).
if(NOT LOL_SANITIZE)
  add_subdirectory(packaging)
endif()
