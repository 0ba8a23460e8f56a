apprentice_add_module(report
  SOURCES
    report.cc
    svg.cc
    evaluation_report.cc
    pbd_report.cc
  DEPENDS apprentice::core apprentice::io apprentice::eval apprentice::pbd
  PRIVATE_DEPENDS fmt::fmt)
