# Tests of src/pbd; each file mirrors a source file.
apprentice_add_test(pbd_model_test
  SOURCES markov_test.cc object_model_test.cc metrics_test.cc optimise_test.cc
  DEPENDS apprentice::pbd)
apprentice_add_test(pbd_segment_test
  SOURCES polynomial_test.cc segmentation_test.cc process_test.cc live_test.cc live_input_test.cc
    action_plan_test.cc
  DEPENDS apprentice::pbd)
apprentice_add_test(pbd_io_test
  SOURCES catalogue_test.cc catalogue_json_test.cc import_test.cc recording_test.cc recording_files_test.cc information_system_test.cc
    information_system_writer_test.cc
  DEPENDS apprentice::pbd)
apprentice_add_test(pbd_system_test
  SOURCES system_test.cc system_folds_test.cc system_locations_test.cc
  DEPENDS apprentice::pbd apprentice::demonstrator apprentice::report)
apprentice_add_test(pbd_tuning_test
  SOURCES tuning_test.cc
  DEPENDS apprentice::pbd apprentice::demonstrator)
