apprentice_add_test(io_test
  SOURCES csv_test.cc text_test.cc file_test.cc json_test.cc labels_csv_test.cc dataset_io_test.cc folder_transaction_test.cc paths_test.cc
    import_jigsaws_test.cc import_ts_test.cc import_libras_test.cc import_icsc_test.cc import_rosbag_test.cc
    archive_test.cc hmm_file_test.cc hhmm_file_test.cc imitation_file_test.cc primitive_tree_file_test.cc hmm_results_test.cc signal_file_test.cc sequence_input_test.cc assist_frames_test.cc
  DEPENDS apprentice::io)
target_link_libraries(io_test PRIVATE ZLIB::ZLIB BZip2::BZip2 PkgConfig::LZ4)
