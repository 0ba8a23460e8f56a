apprentice_add_module(imitation
  SOURCES
    imitation.cc
    retrieval_eval.cc
  DEPENDS apprentice::core apprentice::signal apprentice::models apprentice::train
          apprentice::generate
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
