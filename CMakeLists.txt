cmake_minimum_required(VERSION 3.25)
project(apprentice VERSION 0.1.0 DESCRIPTION "Learning manipulation from human demonstration"
        LANGUAGES CXX)

set(APPRENTICE_STANDALONE OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(APPRENTICE_STANDALONE ON)
endif()

option(APPRENTICE_BUILD_CLI "Build the apprentice command-line tool" ON)
option(APPRENTICE_BUILD_TESTS "Build the test suite" ${APPRENTICE_STANDALONE})
option(APPRENTICE_BUILD_BENCH "Build the Google Benchmark kernels" ${APPRENTICE_STANDALONE})
option(APPRENTICE_BUILD_FUZZERS "Build libFuzzer targets (clang only)" OFF)
option(APPRENTICE_PORTABLE "Build for a generic x86-64 baseline instead of -march=native" OFF)
option(APPRENTICE_WERROR "Treat warnings as errors" ON)
option(APPRENTICE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache, set to hit from any clone path: base_dir turns the absolute paths of the
# sources and include folders under the clone into relative ones, and hash_dir off
# leaves the build folder's path out of the hash (it only names debug info's
# compilation folder). A user's own CCACHE_* settings still apply otherwise.
# Sloppiness: pch_defines and time_macros let ccache cache sources that use the
# tests' precompiled header; include_file_mtime/ctime let it cache a source whose
# header (such as that precompiled header) was written moments before.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=true
      # The tests' precompiled header (tests/CMakeLists.txt) is cached only with these.
      CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
      # ... and hashed by the path-free checksum beside it (cmake/pch_checksum.cmake).
      CCACHE_PCH_EXTSUM=true
      ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
# libmatio (Debian libmatio-dev) reads MAT v5 files for `dataset import icsc`.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# Compile options shared by every target of ours (not exported to users).
add_library(apprentice_options INTERFACE)
target_compile_options(apprentice_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                    -Wnon-virtual-dtor -Wcast-align
                                                    # Options structs are filled with C++20 designated
                                                    # initialisers that name only what differs from the defaults.
                                                    -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives in libstdc++'s std::string at -O3 (GCC bug 105329), and in
  # the AVX-512 intrinsics Eigen inlines with -march=native (_mm512_undefined_pd,
  # GCC bug 105593). clang (the asan preset) still checks uninitialised use.
  target_compile_options(apprentice_options INTERFACE -Wno-restrict -Wno-maybe-uninitialized)
endif()
if(APPRENTICE_WERROR)
  target_compile_options(apprentice_options INTERFACE -Werror)
endif()
if(NOT APPRENTICE_PORTABLE)
  target_compile_options(apprentice_options INTERFACE $<$<CONFIG:Release,RelWithDebInfo>:-march=native>)
else()
  target_compile_options(apprentice_options INTERFACE -march=x86-64 -mtune=generic)
endif()
if(APPRENTICE_SANITIZE)
  target_compile_options(apprentice_options INTERFACE -fsanitize=address,undefined
                                                      -fno-sanitize-recover=undefined
                                                      -fno-omit-frame-pointer)
  target_link_options(apprentice_options INTERFACE -fsanitize=address,undefined)
endif()
if(APPRENTICE_BUILD_FUZZERS)
  # Coverage instrumentation for everything, so libFuzzer sees inside the library.
  target_compile_options(apprentice_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
install(TARGETS apprentice_options EXPORT apprenticeTargets)

# Generated version and build-provenance header.
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE APPRENTICE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE _git_rc)
if(NOT _git_rc EQUAL 0 OR APPRENTICE_GIT_COMMIT STREQUAL "")
  set(APPRENTICE_GIT_COMMIT "unknown")
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set(APPRENTICE_BUILD_FLAGS "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}}")
if(APPRENTICE_PORTABLE)
  string(APPEND APPRENTICE_BUILD_FLAGS " -march=x86-64")
else()
  string(APPEND APPRENTICE_BUILD_FLAGS " -march=native")
endif()
if(APPRENTICE_SANITIZE)
  string(APPEND APPRENTICE_BUILD_FLAGS " -fsanitize=address,undefined")
endif()
string(REGEX REPLACE " +" " " APPRENTICE_BUILD_FLAGS "${APPRENTICE_BUILD_FLAGS}")
string(STRIP "${APPRENTICE_BUILD_FLAGS}" APPRENTICE_BUILD_FLAGS)
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/apprentice/version.h @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/include/apprentice/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/apprentice)

# apprentice_add_module(NAME SOURCES ... DEPENDS ...): one module = one library target
# apprentice::NAME with its own sources and explicit, downward-only dependencies.
function(apprentice_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  add_library(apprentice_${name} ${M_SOURCES})
  add_library(apprentice::${name} ALIAS apprentice_${name})
  set_target_properties(apprentice_${name} PROPERTIES EXPORT_NAME ${name}
                                                      OUTPUT_NAME apprentice_${name})
  target_include_directories(apprentice_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(apprentice_${name} PUBLIC ${M_DEPENDS}
                        PRIVATE apprentice_options ${M_PRIVATE_DEPENDS})
  target_compile_features(apprentice_${name} PUBLIC cxx_std_20)
  install(TARGETS apprentice_${name} EXPORT apprenticeTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/apprentice/${name}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/apprentice)
endfunction()

add_subdirectory(src/core)
add_subdirectory(src/signal)
add_subdirectory(src/models)
add_subdirectory(src/kinematics)
add_subdirectory(src/assist)
add_subdirectory(src/io)
add_subdirectory(src/train)
add_subdirectory(src/primitives)
add_subdirectory(src/features)
add_subdirectory(src/classify)
add_subdirectory(src/eval)
add_subdirectory(src/recognition)
add_subdirectory(src/imitation)
add_subdirectory(src/pbd)
add_subdirectory(src/generate)
add_subdirectory(src/report)
add_subdirectory(src/demonstrator)
add_subdirectory(src/serve)

add_library(apprentice INTERFACE)
add_library(apprentice::apprentice ALIAS apprentice)
target_link_libraries(apprentice INTERFACE apprentice_core apprentice_io apprentice_models apprentice_train apprentice_signal
                                              apprentice_primitives apprentice_features
                                              apprentice_eval apprentice_pbd apprentice_generate apprentice_demonstrator
                                              apprentice_classify apprentice_recognition apprentice_imitation
                                              apprentice_report apprentice_kinematics apprentice_assist
                                              apprentice_serve)
install(TARGETS apprentice EXPORT apprenticeTargets)

if(APPRENTICE_BUILD_CLI)
  add_subdirectory(apps/cli)
endif()

if(APPRENTICE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(APPRENTICE_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ kernels are not built")
  endif()
endif()

if(APPRENTICE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "APPRENTICE_BUILD_FUZZERS needs clang (libFuzzer)")
  endif()
  add_subdirectory(tests/fuzz)
endif()

install(EXPORT apprenticeTargets NAMESPACE apprentice::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/apprentice)
configure_package_config_file(cmake/apprenticeConfig.cmake.in
  ${PROJECT_BINARY_DIR}/apprenticeConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/apprentice)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/apprenticeConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/apprenticeConfig.cmake
              ${PROJECT_BINARY_DIR}/apprenticeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/apprentice)
