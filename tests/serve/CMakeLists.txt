# Tests of src/serve: the protocol parser, the metrics, the decoder sessions,
# and the in-process server (port 0) with honest and hostile clients.
apprentice_add_test(serve_test
  SOURCES protocol_test.cc metrics_test.cc session_test.cc server_test.cc
    predictor_test.cc recognizer_test.cc
    serve_fixture.cc
  DEPENDS apprentice::serve apprentice::demonstrator apprentice::pbd apprentice::io
    apprentice::recognition)
# Eight honest streams beside six attackers on two server threads: run alone
# (under ASan beside another heavy test the slow consumer was twice dropped
# for another reason before its queue overflowed).
apprentice_add_test(serve_hostile_test SERIAL
  SOURCES hostile_test.cc serve_fixture.cc
  DEPENDS apprentice::serve apprentice::demonstrator apprentice::pbd apprentice::io
    apprentice::recognition)
