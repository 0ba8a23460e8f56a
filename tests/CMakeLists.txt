find_package(GTest REQUIRED)
include(GoogleTest)

# The source paths the tests read data from, compiled into this one file only
# (test_paths.h): a path on every test's command line would miss the compiler
# cache from another clone path.
add_library(apprentice_test_paths STATIC test_paths.cc)
target_link_libraries(apprentice_test_paths PRIVATE apprentice_options)
target_compile_definitions(apprentice_test_paths PRIVATE
  APPRENTICE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
  APPRENTICE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# One precompiled header for every test executable: GoogleTest, Eigen and
# nlohmann-json are parsed once instead of in each of the ~70 test sources
# (issue 14: CI time). The owner target carries the usage requirements every
# test shares (core's EIGEN_MAX_ALIGN_BYTES, fmt's FMT_SHARED, GoogleTest's
# defines, OpenMP's -fopenmp, which every test gets so that _OPENMP is the same
# everywhere), so the header is valid for each of them; the modules add no
# other public definitions.
# GCC 12 sees std::string copies of an impossible size in some tests once
# <string> is precompiled (-Wstringop-overflow and -Warray-bounds false positives of the family of
# GCC bug 105329, which the top CMakeLists.txt names for -Wrestrict).
# Linked after apprentice_options, so that these come after its -Wall.
add_library(apprentice_test_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(apprentice_test_warnings INTERFACE -Wno-stringop-overflow -Wno-array-bounds)
endif()
# Clang: CMake's default use-PCH flags pass the forced include as
# "-Xclang -include -Xclang /abs/cmake_pch.hxx", a path ccache's base_dir
# cannot rewrite, and the preprocessed text then names the build folder (a
# cache miss from every other clone path). The driver's plain "-include"
# finds cmake_pch.hxx.pch beside the header by itself, and ccache rewrites
# its path relative to base_dir.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(CMAKE_CXX_COMPILE_OPTIONS_USE_PCH -include <PCH_HEADER>)
endif()
# An executable, like the tests, so that it is compiled with the same -fPIE.
add_executable(apprentice_test_pch test_pch.cc)
target_link_libraries(apprentice_test_pch PRIVATE apprentice_core apprentice_options apprentice_test_warnings GTest::gmock
                                                  GTest::gtest GTest::gtest_main fmt::fmt
                                                  nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_precompile_headers(apprentice_test_pch PRIVATE
  <gmock/gmock.h> <gtest/gtest.h> <Eigen/Core> <Eigen/Dense> <nlohmann/json.hpp> <fmt/format.h>
  <algorithm> <cmath> <cstdint> <filesystem> <fstream> <functional> <limits> <map> <random> <set>
  <sstream> <string> <string_view> <vector>)

# With ccache, the checksum it hashes instead of the .gch (whose content names
# the build folder), so that test sources hit the cache from another clone path
# (cmake/pch_checksum.cmake; CCACHE_PCH_EXTSUM in the top
# CMakeLists.txt). The tests compile after it is written.
if(CCACHE_PROGRAM)
  set(pch_dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/apprentice_test_pch.dir)
  # The precompiled header CMake builds: GCC's .gch, Clang's .pch.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(pch_file ${pch_dir}/cmake_pch.hxx.pch)
  else()
    set(pch_file ${pch_dir}/cmake_pch.hxx.gch)
  endif()
  set(pch_target apprentice_test_pch)
  string(TOUPPER "${CMAKE_BUILD_TYPE}" pch_config)
  set(pch_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${pch_config}}")
  file(GENERATE OUTPUT ${pch_dir}/pch_flags.rsp CONTENT
"-D$<JOIN:$<TARGET_PROPERTY:${pch_target},COMPILE_DEFINITIONS>,\n-D>
-I$<JOIN:$<TARGET_PROPERTY:${pch_target},INCLUDE_DIRECTORIES>,\n-I>
$<JOIN:$<TARGET_PROPERTY:${pch_target},COMPILE_OPTIONS>,\n>
${pch_flags}
${CMAKE_CXX20_STANDARD_COMPILE_OPTION}
")
  add_custom_command(
    OUTPUT ${pch_file}.sum
    COMMAND ${CMAKE_COMMAND} -DCOMPILER=${CMAKE_CXX_COMPILER} -DRSP=${pch_dir}/pch_flags.rsp
            -DHEADER=${pch_dir}/cmake_pch.hxx -DOUT=${pch_file}.sum
            -P ${PROJECT_SOURCE_DIR}/cmake/pch_checksum.cmake
    DEPENDS ${pch_file} ${pch_dir}/pch_flags.rsp ${PROJECT_SOURCE_DIR}/cmake/pch_checksum.cmake
    COMMENT "Checksum of the tests' precompiled header for ccache"
    VERBATIM)
  add_custom_target(apprentice_test_pch_sum DEPENDS ${pch_file}.sum)
endif()

# apprentice_add_test(NAME [SERIAL] SOURCES ... DEPENDS ...)
# SERIAL: ctest runs each of its tests alone (timing-sensitive tests that a
# sanitizer build beside another heavy test slows past their margins).
function(apprentice_add_test name)
  cmake_parse_arguments(T "SERIAL" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPENDS} apprentice_test_paths apprentice_options apprentice_test_warnings GTest::gmock GTest::gtest GTest::gtest_main fmt::fmt OpenMP::OpenMP_CXX)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_precompile_headers(${name} REUSE_FROM apprentice_test_pch)
  if(TARGET apprentice_test_pch_sum)
    add_dependencies(${name} apprentice_test_pch_sum)
  endif()
  if(T_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(models)
add_subdirectory(kinematics)
add_subdirectory(assist)
add_subdirectory(signal)
add_subdirectory(train)
add_subdirectory(primitives)
add_subdirectory(features)
add_subdirectory(classify)
add_subdirectory(recognition)
add_subdirectory(imitation)
add_subdirectory(eval)
add_subdirectory(pbd)
add_subdirectory(generate)
add_subdirectory(report)
add_subdirectory(demonstrator)
add_subdirectory(serve)
add_subdirectory(cli)
add_subdirectory(mpi)
add_subdirectory(hostile)
add_subdirectory(docs)

# Install + find_package from a user's project (skipped under sanitizers: the
# consumer is built without them).
if(APPRENTICE_BUILD_CLI AND NOT APPRENTICE_SANITIZE)
  add_test(NAME install_and_find_package
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_and_find_package PROPERTIES LABELS install TIMEOUT 300)
endif()
