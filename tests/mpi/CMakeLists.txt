# mpirun end to end (docs/distributed.md): only with the MPI communicator built
# (never in the sanitized build: Open MPI's allocations trip LeakSanitizer);
# the script skips (77) where mpirun is absent.
if(APPRENTICE_WITH_MPI AND APPRENTICE_BUILD_CLI AND NOT APPRENTICE_SANITIZE)
  add_test(NAME mpi_cli_end_to_end
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_cli_test.sh $<TARGET_FILE:apprentice_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(mpi_cli_end_to_end PROPERTIES LABELS quick TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
