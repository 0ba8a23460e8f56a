# Tests of src/assist: seed 004's admittance and assistive impedance laws and the
# simulated co-manipulation.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc comanipulation_test.cc
  DEPENDS apprentice::assist)
