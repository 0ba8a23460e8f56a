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

# apprentice_add_test(NAME SOURCES ... DEPENDS ...)
function(apprentice_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPENDS} apprentice_test_paths apprentice_options GTest::gmock GTest::gtest GTest::gtest_main fmt::fmt)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(models)
add_subdirectory(signal)
add_subdirectory(train)
add_subdirectory(primitives)
add_subdirectory(features)
add_subdirectory(classify)
add_subdirectory(recognition)
add_subdirectory(eval)
add_subdirectory(pbd)
add_subdirectory(report)
add_subdirectory(demonstrator)
add_subdirectory(cli)

# Install + find_package from a user's project (skipped under sanitizers: the
# consumer is built without them).
if(APPRENTICE_BUILD_CLI AND NOT APPRENTICE_SANITIZE)
  add_test(NAME install_and_find_package
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(install_and_find_package PROPERTIES LABELS install TIMEOUT 300)
endif()
