# Google Benchmark kernels (built when APPRENTICE_BUILD_BENCH is ON and the
# parent found `benchmark`). Run them through `make bench`, which calls the
# bench/*.sh scripts; they are never used as test thresholds.

# CSV reading: apprentice::io against a naive std::getline + std::strtod reader
# (bench/csv.sh adds numpy.loadtxt and pandas.read_csv).
add_executable(csv_bench csv_bench.cc)
target_link_libraries(csv_bench PRIVATE apprentice::io benchmark::benchmark apprentice_options fmt::fmt
                                        ZLIB::ZLIB)

# HMM tasks of the shared peer harness (bench/hmm.sh runs it beside the peers).
add_executable(hmm_bench hmm_bench.cc)
target_link_libraries(hmm_bench PRIVATE apprentice::train apprentice::io apprentice_options fmt::fmt
                                        OpenMP::OpenMP_CXX)
target_compile_definitions(hmm_bench PRIVATE EIGEN_DONT_PARALLELIZE)

# The seed 001 preprocessing chain (bench/signal.sh runs it beside scipy).
add_executable(signal_bench signal_bench.cc)
target_link_libraries(signal_bench PRIVATE apprentice::signal apprentice::primitives apprentice::io apprentice_options fmt::fmt)

# Seed 003 on the built-in demonstrator: training per object, 60 s recognition
# latency, live frame cost (bench/pbd.sh).
add_executable(pbd_bench pbd_bench.cc)
target_link_libraries(pbd_bench PRIVATE apprentice::pbd apprentice::demonstrator apprentice::primitives
                                        apprentice_options fmt::fmt OpenMP::OpenMP_CXX)

# The seed 001 frame classifier: libsvm training, our batched prediction against
# svm_predict, the (C, γ) grid (bench/classify.sh).
add_executable(classify_bench classify_bench.cc)
target_include_directories(classify_bench PRIVATE ${LIBSVM_INCLUDE_DIR})
target_link_libraries(classify_bench PRIVATE apprentice::classify apprentice_options
                                             fmt::fmt OpenMP::OpenMP_CXX ${LIBSVM_LIBRARY})

# Seed 001 §5.3 on the built-in demonstrator: a held-out process (new action)
# recognised before and after its structure is searched and embedded
# (docs/new_action.md; scripts/eval.sh runs it).
add_executable(new_action_demo new_action_demo.cc)
target_link_libraries(new_action_demo PRIVATE apprentice::recognition apprentice::classify
                                              apprentice::demonstrator apprentice::pbd
                                              apprentice_options fmt::fmt)

# The two-level HHMM's junction recursions against the flat chain of the same
# product states (bench/hhmm.sh).
add_executable(hhmm_bench hhmm_bench.cc)
target_link_libraries(hhmm_bench PRIVATE apprentice::models benchmark::benchmark apprentice_options)
target_compile_definitions(hhmm_bench PRIVATE EIGEN_DONT_PARALLELIZE)

# Seed 004's 20 Hz online learner update: a frame that closes no segment, one
# that closes one, and the amortised cost (bench/assist.sh).
add_executable(assist_bench assist_bench.cc)
target_link_libraries(assist_bench PRIVATE apprentice::assist benchmark::benchmark apprentice_options)
target_compile_definitions(assist_bench PRIVATE EIGEN_DONT_PARALLELIZE)
