// SPDX-License-Identifier: Apache-2.0
// Fuzzes the "svm-hmm-recognizer" model loader: parse or InputError only; what
// parses must write back to text that parses to the same bytes again, and must
// label a few frames (or refuse them with InvalidArgument, e.g. a decoder that
// gives them probability 0), never crash.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apprentice/core/error.h"
#include "apprentice/recognition/svm_hmm_recognizer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace r = apprentice::recognition;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const r::SvmHmmRecognizerFile m = r::ParseSvmHmmRecognizer(text, "r.json");
    const std::string again =
        apprentice::io::DumpJson(r::SvmHmmRecognizerToJson(m.recognizer, m.header.provenance));
    const r::SvmHmmRecognizerFile round = r::ParseSvmHmmRecognizer(again, "r.json");
    if (apprentice::io::DumpJson(
            r::SvmHmmRecognizerToJson(round.recognizer, round.header.provenance)) != again) {
      __builtin_trap();
    }
    // Three frames of zeros, batch and streamed (a bounded dimension: the SVM's
    // support vectors are in the file).
    const apprentice::FrameMatrix x = apprentice::FrameMatrix::Zero(3, m.recognizer.dimension());
    try {
      const r::SvmHmmRecognition out = m.recognizer.RecognizeFeatures(
          apprentice::ConstFramesView(x.data(), x.rows(), x.cols()), true);
      if (out.labels.num_frames() != 3) __builtin_trap();
      r::SvmHmmStream stream(m.recognizer, 1);
      for (Eigen::Index t = 0; t < x.rows(); ++t) {
        const Eigen::VectorXd row = x.row(t).transpose();
        (void)stream.Push(std::span<const double>(row.data(), static_cast<size_t>(row.size())));
      }
      (void)stream.Finish();
    } catch (const apprentice::InvalidArgument&) {
    }
  } catch (const apprentice::InputError&) {
  }
  return 0;
}
