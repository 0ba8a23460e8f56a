apprentice_add_module(core
  SOURCES
    error.cc
    time_series.cc
    labels.cc
    demonstration.cc
    dataset.cc
    provenance.cc
    edit_distance.cc
    glob.cc
    quantile.cc
    cut.cc
    distributed.cc
  DEPENDS Eigen3::Eigen
  PRIVATE_DEPENDS fmt::fmt)
# The library is built with -march=native by default while a user's program may not be:
# Eigen's heap alignment (and so who may free whose buffers) and fixed-size layouts
# then differ across the boundary. One alignment for everyone who links us keeps
# Eigen objects exchangeable between the library and its users.
target_compile_definitions(apprentice_core PUBLIC EIGEN_MAX_ALIGN_BYTES=64)
