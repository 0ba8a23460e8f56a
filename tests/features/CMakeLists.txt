# Tests of src/features.
apprentice_add_test(features_test SOURCES pipeline_test.cc steps_test.cc DEPENDS apprentice::features)
