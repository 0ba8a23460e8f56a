# Tests of src/assist (seed 004): the admittance and assistive impedance laws, the
# primitive encoding, the symmetric KL rate, the primitive tree and graph, and the
# simulated co-manipulation.
apprentice_add_test(assist_test
  SOURCES admittance_test.cc primitive_tree_test.cc comanipulation_test.cc
  DEPENDS apprentice::assist)
