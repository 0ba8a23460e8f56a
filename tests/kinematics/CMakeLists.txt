# Tests of src/kinematics: the seed-002 arm, its Jacobian and inverse kinematics.
apprentice_add_test(kinematics_test
  SOURCES arm_test.cc ik_test.cc
  DEPENDS apprentice::kinematics)
