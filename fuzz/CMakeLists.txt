# libFuzzer harnesses for every C entry point that takes sizes, options or bytes (LOL_BUILD_FUZZERS;
# clang only, checked in cmake/LolSanitize.cmake). Each is lol_fuzz_<name>, from fuzz_<name>.cpp;
# the seed corpora are in corpus/<name>/, written by lol_fuzz_seeds. scripts/test_reliability.sh
# builds them with ASan + UBSan (the `fuzz` preset) and runs each for a bounded time.
set(lol_fuzzers loss operators light_cone histogram mask_estimator mask_load)
foreach(name IN LISTS lol_fuzzers)
  add_executable(lol_fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(lol_fuzz_${name} PRIVATE lol::lol_static)  # coverage of lol in one binary
  target_include_directories(lol_fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  lol_own_code(lol_fuzz_${name})
  target_link_options(lol_fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(lol_fuzz_seeds make_seeds.cpp)
target_link_libraries(lol_fuzz_seeds PRIVATE lol::lol_static)
lol_own_code(lol_fuzz_seeds)
if(NOT LOL_SANITIZE)
  # Coverage-instrumented lol needs libFuzzer's (or a sanitizer's) callbacks to link.
  target_link_options(lol_fuzz_seeds PRIVATE -fsanitize=fuzzer-no-link)
endif()
