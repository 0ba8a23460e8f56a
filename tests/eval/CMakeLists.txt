# Tests of src/eval.
apprentice_add_test(eval_test SOURCES segmentation_metrics_test.cc evaluation_result_test.cc
                    fold_selection_test.cc protocol_test.cc roc_test.cc assist_replay_test.cc
                    DEPENDS apprentice::eval OpenMP::OpenMP_CXX)
