apprentice_add_module(assist
  SOURCES
    admittance.cc
    prediction.cc
  DEPENDS apprentice::core apprentice::models apprentice::generate
  PRIVATE_DEPENDS fmt::fmt)
