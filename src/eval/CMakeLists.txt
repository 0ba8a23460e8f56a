apprentice_add_module(eval
  SOURCES
    report.cc
    svg.cc
    segmentation_metrics.cc
    evaluation_result.cc
    fold_selection.cc
  DEPENDS apprentice::core apprentice::io
  PRIVATE_DEPENDS fmt::fmt)
