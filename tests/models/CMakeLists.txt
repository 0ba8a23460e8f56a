# Tests of src/models; each file mirrors a source file.
apprentice_add_test(models_test
  SOURCES
    fixed_kernels_test.cc
    hmm_parameters_test.cc
    any_hmm_test.cc
    hmm_test.cc
    online_test.cc
    online_viterbi_test.cc
  DEPENDS apprentice::models)
apprentice_add_test(models_emissions_extra_test
  SOURCES emissions_full_test.cc emissions_discrete_test.cc
  DEPENDS apprentice::models apprentice::train)
apprentice_add_test(models_network_test SOURCES network_test.cc DEPENDS apprentice::models apprentice::train)
apprentice_add_test(models_hhmm_test SOURCES hhmm_test.cc DEPENDS apprentice::models)
