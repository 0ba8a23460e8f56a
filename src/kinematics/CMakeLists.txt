apprentice_add_module(kinematics
  SOURCES
    arm.cc
    ik.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt)
