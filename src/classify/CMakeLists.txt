# libsvm (Debian libsvm-dev) has no CMake package: found by path.
find_path(LIBSVM_INCLUDE_DIR svm.h PATH_SUFFIXES libsvm REQUIRED)
find_library(LIBSVM_LIBRARY svm REQUIRED)
apprentice_add_module(classify
  SOURCES
    smo.cc
    svm.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX ${LIBSVM_LIBRARY})
target_include_directories(apprentice_classify PRIVATE ${LIBSVM_INCLUDE_DIR})
# Eigen's own OpenMP GEMM stays off: our blocks are already parallel, and a
# product must not change its blocking with the thread count.
target_compile_definitions(apprentice_classify PRIVATE EIGEN_DONT_PARALLELIZE)
