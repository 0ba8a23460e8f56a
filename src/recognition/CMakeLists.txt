apprentice_add_module(recognition
  SOURCES
    features.cc
    action_grammar.cc
    classifier_hmm.cc
    gaussian_hmm_network.cc
    hhmm_recognizer.cc
    evaluation.cc
    svm_hmm_recognizer.cc
    svm_hmm_input_stream.cc
    isolated.cc
    new_action.cc
    new_action_experiment.cc
  DEPENDS apprentice::core apprentice::io apprentice::signal apprentice::features apprentice::models
          apprentice::imitation
          apprentice::train apprentice::classify apprentice::eval
  PRIVATE_DEPENDS fmt::fmt OpenMP::OpenMP_CXX)
