apprentice_add_module(core
  SOURCES
    error.cc
    time_series.cc
    labels.cc
    demonstration.cc
    dataset.cc
    provenance.cc
  DEPENDS Eigen3::Eigen
  PRIVATE_DEPENDS fmt::fmt)
