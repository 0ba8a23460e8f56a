# libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined). .ci/run runs each
# within its memory limits on the seed corpus in tests/fuzz/corpus/<name>/.
foreach(target csv dataset_index model hhmm_model imitation_model primitive_tree_model config primitive_file importers result_select live_frame assist_frame input_file catalogue icsc_mat rosbag serve_message svm_hmm_recognizer)
  add_executable(fuzz_${target} ${target}_fuzz.cc)
  target_link_libraries(fuzz_${target} PRIVATE apprentice::apprentice apprentice_options)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
