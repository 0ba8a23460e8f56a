apprentice_add_module(eval
  SOURCES
    segmentation_metrics.cc
    roc.cc
    evaluation_result.cc
    fold_selection.cc
    protocol.cc
  DEPENDS apprentice::core apprentice::io
  PRIVATE_DEPENDS fmt::fmt)
