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
  DEPENDS apprentice::core nlohmann_json::nlohmann_json
  PRIVATE_DEPENDS fmt::fmt ZLIB::ZLIB OpenMP::OpenMP_CXX)
