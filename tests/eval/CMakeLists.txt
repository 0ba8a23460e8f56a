# Tests of src/eval.
apprentice_add_test(eval_test SOURCES report_test.cc svg_test.cc segmentation_metrics_test.cc
                    evaluation_result_test.cc fold_selection_test.cc DEPENDS apprentice::eval)
# A sample report rendered by headless Chromium (tests/eval/report_screenshot_test.sh).
add_executable(eval_report_sample report_sample.cc)
target_link_libraries(eval_report_sample PRIVATE apprentice::eval apprentice_options fmt::fmt)
add_test(NAME eval_report_screenshot
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_screenshot_test.sh
                 $<TARGET_FILE:eval_report_sample> ${PROJECT_SOURCE_DIR})
set_tests_properties(eval_report_screenshot PROPERTIES LABELS quick TIMEOUT 300 SKIP_RETURN_CODE 77)
