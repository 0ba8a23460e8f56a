apprentice_add_module(models
  SOURCES
    hmm_parameters.cc
  DEPENDS apprentice::core apprentice::io
  PRIVATE_DEPENDS fmt::fmt)
