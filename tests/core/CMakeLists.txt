# Tests of src/core; each file mirrors a source file.
apprentice_add_test(core_test
  SOURCES
    time_series_test.cc
    labels_test.cc
    dataset_test.cc
    error_test.cc
    parallel_test.cc
    edit_distance_test.cc
    cut_test.cc
    worker_test.cc
  DEPENDS apprentice::core OpenMP::OpenMP_CXX)
