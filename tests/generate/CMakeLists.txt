# Tests of src/generate; each file mirrors a source file.
apprentice_add_test(generate_test SOURCES retrieval_test.cc gmr_test.cc DEPENDS apprentice::generate)
