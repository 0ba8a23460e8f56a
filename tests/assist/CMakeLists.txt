# Tests of src/assist: seed 004's admittance and assistive impedance laws, and
# the window HMM prediction of section IV.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc
  DEPENDS apprentice::assist)
apprentice_add_test(prediction_test
  SOURCES prediction_test.cc
  DEPENDS apprentice::assist)
