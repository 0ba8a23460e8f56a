apprentice_add_module(pbd
  SOURCES
    catalogue.cc
    import.cc
    recording.cc
    markov.cc
    object_model.cc
    metrics.cc
    optimise.cc
    polynomial.cc
    segmentation.cc
    process.cc
    live.cc
    live_input.cc
    action_plan.cc
    recording_files.cc
    information_system.cc
    information_system_writer.cc
    default_catalogue.cc
    system.cc
    tuning.cc
  DEPENDS apprentice::core apprentice::io apprentice::signal apprentice::primitives
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
# Threads only from our own loops (fixed-order results).
target_compile_definitions(apprentice_pbd PRIVATE EIGEN_DONT_PARALLELIZE)
