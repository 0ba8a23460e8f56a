# The hostile-input suite (issue 15): end-to-end scripts, one per family of
# hostile input (paths, bounded readers, parameters, the CLI's contract), each
# checking exit code, message, that nothing is written and, in builds without
# sanitizers, that the rejecting process stays under 256 MB of peak RSS
# (hostile_lib.sh). Every *_test.sh in this folder is one CTest test.
add_executable(run_bounded run_bounded.cc)
target_link_libraries(run_bounded PRIVATE apprentice_options)

if(APPRENTICE_BUILD_CLI)
  file(GLOB hostile_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.sh)
  set(hostile_env "RUN_BOUNDED=$<TARGET_FILE:run_bounded>")
  if(NOT APPRENTICE_SANITIZE)
    list(APPEND hostile_env HOSTILE_MEMORY_MB=256)
  endif()
  foreach(script ${hostile_scripts})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME hostile_${name} COMMAND bash ${script} $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
    set_tests_properties(hostile_${name} PROPERTIES LABELS quick TIMEOUT 600 ENVIRONMENT "${hostile_env}")
  endforeach()
endif()
