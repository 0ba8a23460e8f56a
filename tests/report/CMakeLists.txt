# Tests of src/report.
apprentice_add_test(report_test SOURCES report_test.cc svg_test.cc evaluation_report_test.cc
                    imitation_report_test.cc
                    DEPENDS apprentice::report)
# A sample report rendered by headless Chromium (tests/report/report_screenshot_test.sh).
add_executable(report_sample report_sample.cc)
target_link_libraries(report_sample PRIVATE apprentice::report apprentice_options fmt::fmt)
add_test(NAME report_screenshot
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_screenshot_test.sh
                 $<TARGET_FILE:report_sample> ${PROJECT_SOURCE_DIR})
set_tests_properties(report_screenshot PROPERTIES LABELS quick TIMEOUT 300 SKIP_RETURN_CODE 77)
# The reports the CLI writes, rendered by chromium at 1400 px through
# playwright-core (tests/browser/): no table or element wider than the page,
# fold details collapsed; screenshots kept in the build folder. Skips (77)
# without node, tests/browser/node_modules or chromium. Not in sanitizer
# builds: the layout does not depend on them, and the JIGSAWS run would be slow.
if(APPRENTICE_BUILD_CLI AND NOT APPRENTICE_SANITIZE)
  add_test(NAME report_browser
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/report_browser_test.sh
                   $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}/tests/browser)
  set_tests_properties(report_browser PROPERTIES LABELS "quick;browser" TIMEOUT 600
                                                 SKIP_RETURN_CODE 77)
endif()
