apprentice_add_module(features
  SOURCES
    pipeline.cc
    steps.cc
  DEPENDS apprentice::core apprentice::io apprentice::signal apprentice::primitives
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
target_compile_options(apprentice_features PRIVATE -ffp-contract=off)
