# Documentation that the tests hold to the binary (issue 15): the CLI reference
# is the binary's own --help (scripts/gen-cli-reference.sh), and the README's
# console blocks run as written (console_blocks.py).
if(APPRENTICE_BUILD_CLI)
  add_test(NAME docs_cli_reference
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/gen-cli-reference.sh --check
                   $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR}/docs/cli-reference.md)
  set_tests_properties(docs_cli_reference PROPERTIES LABELS quick TIMEOUT 60)
  add_test(NAME docs_readme_tour
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_tour_test.sh $<TARGET_FILE:apprentice_cli>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_readme_tour PROPERTIES LABELS quick TIMEOUT 600)
  add_test(NAME docs_hhmm_page
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_tour_test.sh $<TARGET_FILE:apprentice_cli>
                   ${PROJECT_SOURCE_DIR} docs/hhmm.md)
  set_tests_properties(docs_hhmm_page PROPERTIES LABELS quick TIMEOUT 120)
  # docs/pbd.md section 8.1: from a folder of CSVs to an action plan (issue 21).
  add_test(NAME docs_pbd_walkthrough
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_tour_test.sh $<TARGET_FILE:apprentice_cli>
                   ${PROJECT_SOURCE_DIR} docs/pbd.md)
  set_tests_properties(docs_pbd_walkthrough PROPERTIES LABELS quick TIMEOUT 120)
  # docs/imitation.md section 1: seed 002 on a generated two-modality dataset (issue 17).
  add_test(NAME docs_imitation_page
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_tour_test.sh $<TARGET_FILE:apprentice_cli>
                   ${PROJECT_SOURCE_DIR} docs/imitation.md)
  set_tests_properties(docs_imitation_page PROPERTIES LABELS quick TIMEOUT 120)
endif()
