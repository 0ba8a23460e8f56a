# Tests of src/recognition.
apprentice_add_test(recognition_test SOURCES segmentation_test.cc evaluation_test.cc
                    DEPENDS apprentice::recognition)
apprentice_add_test(isolated_test SOURCES isolated_test.cc DEPENDS apprentice::recognition)
apprentice_add_test(new_action_test SOURCES new_action_test.cc DEPENDS apprentice::recognition)
apprentice_add_test(hhmm_recognizer_test SOURCES hhmm_recognizer_test.cc DEPENDS apprentice::recognition)
apprentice_add_test(two_level_evaluation_test SOURCES two_level_evaluation_test.cc
                    DEPENDS apprentice::recognition apprentice::demonstrator)
apprentice_add_test(svm_hmm_recognizer_test SOURCES svm_hmm_recognizer_test.cc
                    DEPENDS apprentice::recognition)
apprentice_add_test(imitation_eval_test SOURCES imitation_eval_test.cc DEPENDS apprentice::recognition)
