# Tests of src/models; each file mirrors a source file.
apprentice_add_test(models_test
  SOURCES
    hmm_parameters_test.cc
  DEPENDS apprentice::models)
# EXPECT_THAT / testing::HasSubstr come from gMock.
target_link_libraries(models_test PRIVATE GTest::gmock)
