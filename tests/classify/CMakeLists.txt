# Tests of src/classify. libsvm itself is linked as the reference of prediction.
apprentice_add_test(classify_test SOURCES svm_test.cc DEPENDS apprentice::classify apprentice::io)
target_include_directories(classify_test PRIVATE ${LIBSVM_INCLUDE_DIR})
target_link_libraries(classify_test PRIVATE ${LIBSVM_LIBRARY} OpenMP::OpenMP_CXX)
# The solver's private header (src/classify/smo.h), tested against libsvm.
target_include_directories(classify_test PRIVATE ${PROJECT_SOURCE_DIR}/src/classify)
