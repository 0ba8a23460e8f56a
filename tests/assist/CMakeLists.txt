# Tests of src/assist (seed 004): the admittance and assistive impedance laws, the
# online segmentation, the primitive encoding, the symmetric KL rate, the primitive
# tree and graph, the window HMM prediction of section IV, and the simulated
# co-manipulation.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc segmentation_test.cc primitive_tree_test.cc prediction_test.cc
          comanipulation_test.cc
  DEPENDS apprentice::assist)
