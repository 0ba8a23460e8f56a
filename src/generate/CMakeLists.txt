apprentice_add_module(generate
  SOURCES
    retrieval.cc
    gmr.cc
  DEPENDS apprentice::core apprentice::signal apprentice::models
  PRIVATE_DEPENDS fmt::fmt)
