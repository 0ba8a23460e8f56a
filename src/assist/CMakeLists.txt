apprentice_add_module(assist
  SOURCES
    admittance.cc
    segmentation.cc
    primitive_model.cc
    primitive_tree.cc
    prediction.cc
    comanipulation.cc
    online_learner.cc
  DEPENDS apprentice::core apprentice::models apprentice::train apprentice::generate
  PRIVATE_DEPENDS fmt::fmt)
