find_package(GTest REQUIRED)
include(GoogleTest)

# apprentice_add_test(NAME SOURCES ... DEPENDS ...)
function(apprentice_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPENDS} apprentice_options GTest::gtest GTest::gtest_main fmt::fmt)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    APPRENTICE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    APPRENTICE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS quick)
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(models)
add_subdirectory(cli)
