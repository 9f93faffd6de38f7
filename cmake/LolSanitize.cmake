# Sanitizers for lol's own targets (the library, its kernels, tests, examples, benchmarks and
# fuzzers; never the third-party code they link). LOL_SANITIZE is one of
#   ""                   none (the default)
#   "address,undefined"  AddressSanitizer (with LeakSanitizer) + UndefinedBehaviorSanitizer
#   "thread"             ThreadSanitizer
# Every report is fatal: UBSan does not recover (-fno-sanitize-recover=all), and ASan and TSan
# stop at their first report by default (scripts/test_reliability.sh also sets halt_on_error).
set(LOL_SANITIZE "" CACHE STRING
    "Sanitizers for lol's own targets: empty, address,undefined or thread")
set_property(CACHE LOL_SANITIZE PROPERTY STRINGS "" "address,undefined" "thread")

set(lol_sanitize_flags "")
if(LOL_SANITIZE STREQUAL "address,undefined")
  set(lol_sanitize_flags -fsanitize=address,undefined -fno-sanitize-recover=all)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC leaves float-to-int overflow out of -fsanitize=undefined; clang includes it.
    list(APPEND lol_sanitize_flags -fsanitize=float-cast-overflow)
  endif()
elseif(LOL_SANITIZE STREQUAL "thread")
  set(lol_sanitize_flags -fsanitize=thread)
elseif(NOT LOL_SANITIZE STREQUAL "")
  message(FATAL_ERROR
          "LOL_SANITIZE = \"${LOL_SANITIZE}\": must be empty, \"address,undefined\" or \"thread\"")
endif()
if(lol_sanitize_flags)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "LOL_SANITIZE needs GCC or Clang, not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Whole stacks in reports.
  list(APPEND lol_sanitize_flags -fno-omit-frame-pointer)
  message(STATUS "lol: sanitizers ${LOL_SANITIZE} on lol's own targets")
endif()

# LOL_BUILD_FUZZERS (fuzz/): libFuzzer harnesses, clang only. lol's own code is then compiled with
# libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link), so use it in a build of its
# own (the `fuzz` preset: the library and the harnesses, with ASan + UBSan).
option(LOL_BUILD_FUZZERS "Build the libFuzzer harnesses in fuzz/ (clang only)" OFF)
if(LOL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "LOL_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  list(APPEND lol_sanitize_flags -fsanitize=fuzzer-no-link)
endif()

# Compiles and links `target` with the sanitizers (a no-op when LOL_SANITIZE is empty).
# Called by lol_own_code() for every target of lol's.
function(lol_sanitize target)
  if(NOT lol_sanitize_flags)
    return()
  endif()
  target_compile_options(${target} PRIVATE ${lol_sanitize_flags})
  get_target_property(type ${target} TYPE)
  if(NOT type STREQUAL "OBJECT_LIBRARY" AND NOT type STREQUAL "STATIC_LIBRARY")
    target_link_options(${target} PRIVATE ${lol_sanitize_flags})
    if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND LOL_SANITIZE MATCHES "undefined")
      # A C program (examples/c_example.c) linked by clang gets the C runtime of UBSan only;
      # liblol's C++ checks (vptr) need its C++ part, which needs libstdc++.
      target_link_options(${target} PRIVATE
        $<$<LINK_LANGUAGE:C>:-fsanitize-link-c++-runtime -lstdc++>)
    endif()
  endif()
endfunction()
