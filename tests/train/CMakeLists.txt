# Tests of src/train; each file mirrors a source file.
apprentice_add_test(train_test
  SOURCES
    baum_welch_test.cc
    constrain_test.cc
    selection_test.cc
    initialize_test.cc
    restarts_test.cc
    hhmm_training_test.cc
  DEPENDS apprentice::train OpenMP::OpenMP_CXX)
