# Tests of src/imitation.
apprentice_add_test(imitation_test SOURCES imitation_test.cc DEPENDS apprentice::imitation)
