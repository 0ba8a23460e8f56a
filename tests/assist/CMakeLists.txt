# Tests of src/assist: seed 004's admittance and assistive impedance laws, the
# online segmentation, the primitive encoding, the symmetric KL rate, the
# primitive tree and graph, the simulated co-manipulation, the online learner,
# and the window HMM prediction of section IV.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc segmentation_test.cc primitive_tree_test.cc
          comanipulation_test.cc online_learner_test.cc
  DEPENDS apprentice::assist)
apprentice_add_test(prediction_test
  SOURCES prediction_test.cc
  DEPENDS apprentice::assist)
