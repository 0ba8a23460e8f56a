find_package(CLI11 REQUIRED)
add_executable(apprentice_cli main.cc terminal.cc dataset_commands.cc model_commands.cc hmm_commands.cc
                              hhmm_commands.cc
                              features_commands.cc primitives_commands.cc paths.cc
                              pbd_commands.cc pbd_import_commands.cc pbd_live.cc line_source.cc eval_commands.cc
                              results_commands.cc imitate_commands.cc
                              imitate_evaluate_commands.cc assist_commands.cc
                              assist_simulate_commands.cc assist_live.cc assist_anchor.cc
                              serve_commands.cc stream_commands.cc svm_hmm_flags.cc
                              recognize_commands.cc)
set_target_properties(apprentice_cli PROPERTIES OUTPUT_NAME apprentice)
target_link_libraries(apprentice_cli PRIVATE apprentice::apprentice apprentice::train apprentice_options CLI11::CLI11 fmt::fmt
                                             OpenMP::OpenMP_CXX)
if(APPRENTICE_WITH_MPI)
  # main.cc starts MPI when mpirun started the process (docs/distributed.md).
  target_compile_definitions(apprentice_cli PRIVATE APPRENTICE_WITH_MPI=1)
endif()
install(TARGETS apprentice_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
