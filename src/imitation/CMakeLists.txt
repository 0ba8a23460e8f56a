apprentice_add_module(imitation
  SOURCES
    imitation.cc
    reproduce.cc
    retrieval_eval.cc
  DEPENDS apprentice::core apprentice::signal apprentice::models apprentice::train
    apprentice::generate apprentice::kinematics
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
