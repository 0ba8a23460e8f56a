apprentice_add_module(demonstrator
  SOURCES
    config.cc
    motion.cc
    subject.cc
    sensors.cc
    scripts.cc
    generator.cc
    generate_system.cc
    seed000.cc
    seed002.cc
  DEPENDS apprentice::core apprentice::io apprentice::signal apprentice::pbd apprentice::kinematics
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
