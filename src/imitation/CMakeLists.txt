apprentice_add_module(imitation
  SOURCES
    imitation.cc
  DEPENDS apprentice::core apprentice::signal apprentice::models apprentice::train
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
