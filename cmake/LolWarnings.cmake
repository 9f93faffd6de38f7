# Flags for lol's own code only (never global): warnings, errors, the floating-point rules
# that make every SIMD target compute the same elementwise bits, and the sanitizers LOL_SANITIZE
# asks for (cmake/LolSanitize.cmake).
include(${CMAKE_CURRENT_LIST_DIR}/LolSanitize.cmake)

function(lol_own_code target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>
      $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic>
      -ffp-contract=off -fno-math-errno)
    if(LOL_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
  lol_sanitize(${target})
endfunction()
