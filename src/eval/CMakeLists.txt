apprentice_add_module(eval
  SOURCES
    segmentation_metrics.cc
    roc.cc
    evaluation_result.cc
    fold_selection.cc
    protocol.cc
    assist_replay.cc
  DEPENDS apprentice::core apprentice::io apprentice::assist apprentice::signal
  PRIVATE_DEPENDS fmt::fmt)
