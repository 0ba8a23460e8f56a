apprentice_add_module(report
  SOURCES
    report.cc
    svg.cc
    evaluation_report.cc
    pbd_report.cc
    imitation_report.cc
    assist_report.cc
  DEPENDS apprentice::core apprentice::io apprentice::eval apprentice::pbd
    apprentice::imitation apprentice::generate apprentice::assist
  PRIVATE_DEPENDS fmt::fmt)
