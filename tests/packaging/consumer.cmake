# One packaging test: an outside project of tests/consumer built and run against lol.
#   KIND=cmake: the CMake project SOURCE, configured with OPTIONS ("|"-separated)
#   KIND=pkgconfig: tests/consumer/pkgconfig/Makefile with PKG_CONFIG_DIR
# EXPECT_FAILURE (regex, KIND=cmake): the configure step must fail with a message matching it.
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

if(KIND STREQUAL "pkgconfig")
  lol_pkgconfig_consumer(${CONSUMERS} ${BINARY_DIR} ${PKG_CONFIG_DIR})
elseif(DEFINED EXPECT_FAILURE)
  lol_split(options "${OPTIONS}")
  file(REMOVE_RECURSE ${BINARY_DIR})
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE} -B ${BINARY_DIR} -G ${GENERATOR}
    -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM} -DCMAKE_C_COMPILER=${C_COMPILER} --no-warn-unused-cli
    ${options} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  message("${out}")
  if(rc EQUAL 0 OR NOT out MATCHES "${EXPECT_FAILURE}")
    message(FATAL_ERROR "configuring ${SOURCE} should have failed with '${EXPECT_FAILURE}'")
  endif()
else()
  lol_split(options "${OPTIONS}")
  lol_cmake_consumer(${SOURCE} ${BINARY_DIR} ${options})
endif()
