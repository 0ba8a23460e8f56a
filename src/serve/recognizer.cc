// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/recognizer.h"

#include <span>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::serve {

RecognizerRegistry::RecognizerRegistry(const std::string& root)
    : ModelFiles(root, recognition::kSvmHmmRecognizerKind, "recognizer",
                 [](const std::string& name, const std::string& file) {
                   recognition::SvmHmmRecognizerFile f = recognition::ReadSvmHmmRecognizer(file);
                   // A stream built once here refuses a recogniser that cannot
                   // run live (InvalidArgument, e.g. a per-trial
                   // normalisation): the file is then an error, not a model.
                   const recognition::SvmHmmInputStream probe(f.recognizer, 0);
                   (void)probe;
                   std::vector<std::string> channels;
                   for (const auto& c : f.recognizer.features()->pipeline().input_channels()) {
                     channels.push_back(c.name);
                   }
                   return std::make_shared<const RecognizerModel>(
                       RecognizerModel{name, file, std::move(f.recognizer), std::move(channels)});
                 }) {}

RecognizerSession::RecognizerSession(std::string id, std::shared_ptr<const RecognizerModel> model,
                                     int64_t lag)
    : id_(std::move(id)), model_(std::move(model)), stream_(model_->recognizer, lag) {}

void RecognizerSession::Decided(const std::vector<int32_t>& labels, std::vector<std::string>& out) {
  for (const int32_t id : labels) {
    out.push_back(Format(GestureMessage{decided_++, id, model_->recognizer.labels().Name(id)}));
  }
}

bool RecognizerSession::Push(const AssistFrame& frame, int64_t line,
                             std::vector<std::string>& out) {
  if (!Accepts(frame, last_time_, line, out)) return false;
  std::vector<int32_t> labels;
  try {
    labels = stream_.Push(frame.time, std::span<const double>(frame.values));
  } catch (const InvalidArgument& e) {
    // A value the pipeline refuses.
    out.push_back(Format(MessageError{line, "", "a frame the recognizer accepts", e.what()}));
    return false;
  }
  ++frames_;
  last_time_ = frame.time;
  Decided(labels, out);
  return true;
}

void RecognizerSession::Finish(std::vector<std::string>& out) {
  if (frames_ == 0) return;
  try {
    Decided(stream_.Finish(), out);
  } catch (const InvalidArgument& e) {
    out.push_back(Format(MessageError{0, "", "a stream the recognizer can finish", e.what()}));
  }
}

}  // namespace apprentice::serve
