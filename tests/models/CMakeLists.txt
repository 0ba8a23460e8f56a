# Tests of src/models; each file mirrors a source file.
apprentice_add_test(models_test
  SOURCES
    hmm_parameters_test.cc
    hmm_test.cc
    online_test.cc
  DEPENDS apprentice::models)
