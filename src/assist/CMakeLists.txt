apprentice_add_module(assist
  SOURCES
    admittance.cc
    comanipulation.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt)
