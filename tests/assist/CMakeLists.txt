# Tests of src/assist: seed 004's admittance and assistive impedance laws.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc segmentation_test.cc
  DEPENDS apprentice::assist)
