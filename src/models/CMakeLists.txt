apprentice_add_module(models
  SOURCES
    hmm_parameters.cc
    any_hmm.cc
    hmm.cc
    emissions.cc
    any_hhmm.cc
    online.cc
    online_viterbi.cc
    emissions_full.cc
    emissions_discrete.cc
    network.cc
    hhmm.cc
    sampling.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt)
# Our parallelism is across sequences; Eigen must not start threads of its own
# inside those loops (and its results must not depend on the thread count).
target_compile_definitions(apprentice_models PRIVATE EIGEN_DONT_PARALLELIZE)
