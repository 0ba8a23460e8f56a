apprentice_add_module(io
  SOURCES
    file.cc
    text.cc
    csv.cc
    json.cc
    labels_csv.cc
    dataset_io.cc
    model_file.cc
    folder_transaction.cc
    import_text.cc
    import_jigsaws.cc
    import_ts.cc
    import_libras.cc
    import_icsc.cc
    import_rosbag.cc
    archive.cc
    hmm_file.cc
    hhmm_file.cc
    imitation_file.cc
    primitive_tree_file.cc
    signal_file.cc
    sequence_input.cc
    hmm_results.cc
    svm_file.cc
    assist_frames.cc
    paths.cc
  DEPENDS apprentice::core apprentice::signal apprentice::models apprentice::train apprentice::classify
          apprentice::imitation apprentice::assist
          nlohmann_json::nlohmann_json
  PRIVATE_DEPENDS fmt::fmt ZLIB::ZLIB PkgConfig::MATIO BZip2::BZip2 PkgConfig::LZ4 OpenMP::OpenMP_CXX)
