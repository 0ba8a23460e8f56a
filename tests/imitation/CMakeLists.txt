# Tests of src/imitation.
apprentice_add_test(imitation_test SOURCES imitation_test.cc DEPENDS apprentice::imitation)
apprentice_add_test(reproduce_test SOURCES reproduce_test.cc
  DEPENDS apprentice::imitation apprentice::demonstrator)
apprentice_add_test(retrieval_eval_test SOURCES retrieval_eval_test.cc DEPENDS apprentice::imitation)
