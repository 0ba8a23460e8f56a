apprentice_add_module(signal
  SOURCES
    edge_mode.cc
    window.cc
    median.cc
    gaussian.cc
    moving_average.cc
    savgol.cc
    derivative.cc
    scaling.cc
    resample.cc
    spline.cc
    rotation.cc
    pca.cc
    kmeans.cc
  DEPENDS apprentice::core
  PRIVATE_DEPENDS fmt::fmt)
# No fused multiply-add contraction: the batch and the streaming form of a
# filter run the same arithmetic in differently vectorised loops, and their
# outputs must be bit-identical (and identical across -march settings).
target_compile_options(apprentice_signal PRIVATE -ffp-contract=off)
