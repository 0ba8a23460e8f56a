if(APPRENTICE_BUILD_CLI)
  add_test(NAME cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME hmm_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hmm_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(hmm_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME hhmm_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hhmm_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(hhmm_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME features_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/features_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(features_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME primitives_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/primitives_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(primitives_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME serve_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(serve_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 120)
  add_test(NAME pbd_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pbd_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(pbd_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 600)
  add_test(NAME sensors_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sensors_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(sensors_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME import_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/import_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(import_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME assist_learn_predict_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/assist_learn_predict.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(assist_learn_predict_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME dataset_import_icsc_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dataset_import_icsc.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(dataset_import_icsc_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME dataset_import_rosbag_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dataset_import_rosbag.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(dataset_import_rosbag_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME pbd_import_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pbd_import_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(pbd_import_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  # issue 19: 8 streams through `apprentice serve` (about 25 s) and the dashboard in chromium
  # (about 15 s; exit 77 = skipped without node, tests/browser/node_modules or chromium).
  add_test(NAME serve_stream_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/serve_stream_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(serve_stream_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  if(NOT APPRENTICE_SANITIZE)  # as report_browser: the page does not depend on them
    add_test(NAME dashboard_browser
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/dashboard_browser_test.sh $<TARGET_FILE:apprentice_cli>
                     ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/tests/browser)
    set_tests_properties(dashboard_browser PROPERTIES LABELS "quick;browser" TIMEOUT 300 SKIP_RETURN_CODE 77)
  endif()
  add_test(NAME eval_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/eval_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(eval_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 600)
  add_test(NAME recognize_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/recognize_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(recognize_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME open_set_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/open_set_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(open_set_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME generate_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/generate_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(generate_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME seed002_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/seed002_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(seed002_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME folder_kill_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/folder_kill_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(folder_kill_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME tune_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tune_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(tune_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME imitate_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/imitate_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(imitate_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME imitate_reproduce_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/imitate_reproduce_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(imitate_reproduce_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME eval_imitation_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/eval_imitation_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(eval_imitation_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME imitate_report_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/imitate_report_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(imitate_report_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME cut_evaluate_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cut_evaluate_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cut_evaluate_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME assist_simulate_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/assist_simulate.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(assist_simulate_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
  add_test(NAME assist_live_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/assist_live.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(assist_live_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300)
endif()
