# Tests of src/demonstrator.
apprentice_add_test(demonstrator_test
  SOURCES config_test.cc motion_test.cc generator_test.cc seed000_test.cc seed002_test.cc
  DEPENDS apprentice::demonstrator apprentice::primitives)
