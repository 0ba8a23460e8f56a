apprentice_add_module(train
  SOURCES
    baum_welch.cc
    initialize.cc
    selection.cc
    restarts.cc
    hhmm_training.cc
  DEPENDS apprentice::models
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
target_compile_definitions(apprentice_train PRIVATE EIGEN_DONT_PARALLELIZE)
