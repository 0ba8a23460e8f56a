apprentice_add_module(assist
  SOURCES
    admittance.cc
    segmentation.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt)
