# Helpers of the packaging tests (cmake -P scripts). The caller defines GENERATOR, MAKE_PROGRAM,
# C_COMPILER, CXX_COMPILER, CTEST, MAKE, READELF and SONAME, as tests/packaging/CMakeLists.txt
# passes them.
cmake_minimum_required(VERSION 3.20)

# Runs a command, prints what it wrote, and stops the test if it fails. Sets lol_run_output.
function(lol_run what)
  list(JOIN ARGN " " line)
  message(STATUS "${what}: ${line}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  message("${out}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc})")
  endif()
  set(lol_run_output "${out}" PARENT_SCOPE)
endfunction()

# "a|b|c" (how a list crosses add_test's command line) -> "a;b;c".
function(lol_split var value)
  string(REPLACE "|" ";" list "${value}")
  set(${var} "${list}" PARENT_SCOPE)
endfunction()

# Fails unless `program` records liblol.so's SONAME (how = shared) or does not need liblol at all
# (how = static).
function(lol_check_links program how)
  lol_run("dynamic section of ${program}" ${READELF} -d ${program})
  if(how STREQUAL "shared" AND NOT lol_run_output MATCHES "\\(NEEDED\\)[^\n]*\\[${SONAME}\\]")
    message(FATAL_ERROR "${program} does not record NEEDED ${SONAME}")
  elseif(how STREQUAL "static" AND lol_run_output MATCHES "\\[liblol")
    message(FATAL_ERROR "${program} is linked statically with lol but needs a liblol at run time")
  endif()
endfunction()

# Configures, builds and runs (its ctest) the outside CMake project `source` in `binary`, from
# scratch, with the compilers of the lol build under test. Extra arguments go to the configure
# step. The programs it names `*_static` are checked not to need liblol, the others to need it.
function(lol_cmake_consumer source binary)
  file(REMOVE_RECURSE ${binary})
  lol_run("configure ${source}" ${CMAKE_COMMAND} -S ${source} -B ${binary} -G ${GENERATOR}
    -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_CXX_COMPILER=${CXX_COMPILER} --no-warn-unused-cli
    ${ARGN})
  lol_run("build" ${CMAKE_COMMAND} --build ${binary} --parallel 2)
  lol_run("run" ${CTEST} --test-dir ${binary} --output-on-failure)
  file(GLOB programs LIST_DIRECTORIES false ${binary}/lol_consumer*)
  if(NOT programs)
    message(FATAL_ERROR "${source} built no lol_consumer* program")
  endif()
  foreach(program IN LISTS programs)
    if(program MATCHES "_static$")
      lol_check_links(${program} static)
    else()
      lol_check_links(${program} shared)
    endif()
  endforeach()
endfunction()

# Builds and runs tests/consumer/pkgconfig/Makefile in `binary` with lol's lol.pc in
# `pc_dir`: plain make, the compilers of the lol build, shared and fully static. A fourth
# argument is a directory that holds a package's files as they would be under / (a .deb extracted
# with dpkg-deb -x): pkg-config prefixes it to lol.pc's paths (PKG_CONFIG_SYSROOT_DIR).
function(lol_pkgconfig_consumer consumers binary pc_dir)
  file(REMOVE_RECURSE ${binary})
  file(MAKE_DIRECTORY ${binary})
  set(ENV{PKG_CONFIG_PATH} ${pc_dir})
  if(ARGC GREATER 3)
    set(ENV{PKG_CONFIG_SYSROOT_DIR} ${ARGV3})
  endif()
  lol_run("make" ${MAKE} -C ${binary} -f ${consumers}/pkgconfig/Makefile SRCDIR=${consumers}
    CC=${C_COMPILER} CXX=${CXX_COMPILER} run)
  lol_check_links(${binary}/consumer_c shared)
  lol_check_links(${binary}/consumer_cxx shared)
  lol_check_links(${binary}/consumer_c_static static)
  lol_check_links(${binary}/consumer_cxx_static static)
endfunction()
