# Tests of src/signal; each file mirrors a source file, plus the seed 001 chain.
apprentice_add_test(signal_test
  SOURCES
    edge_mode_test.cc
    median_test.cc
    gaussian_test.cc
    moving_average_test.cc
    savgol_test.cc
    derivative_test.cc
    scaling_test.cc
    chain_test.cc
    allocation_test.cc
    output_buffer_test.cc
  DEPENDS apprentice::signal)
# Each of these has its own binary so they build and fail independently.
apprentice_add_test(signal_resample_test SOURCES resample_test.cc spline_test.cc DEPENDS apprentice::signal)
apprentice_add_test(signal_rotation_test SOURCES rotation_test.cc DEPENDS apprentice::signal)
apprentice_add_test(signal_pca_test SOURCES pca_test.cc kmeans_test.cc DEPENDS apprentice::signal)
