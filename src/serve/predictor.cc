// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/predictor.h"

#include <fmt/format.h>
#include <Eigen/Core>

#include "apprentice/core/error.h"

namespace apprentice::serve {

PredictorRegistry::PredictorRegistry(const std::string& root)
    : ModelFiles(root, "primitive-tree", "predictor",
                 [](const std::string& name, const std::string& file) {
                   auto m = std::make_shared<PredictorModel>();
                   m->name = name;
                   m->file = file;
                   m->model = io::ReadPrimitiveTreeModel(file).model;
                   return std::shared_ptr<const PredictorModel>(std::move(m));
                 }) {}

bool FrameSession::Accepts(const AssistFrame& frame, double last_time, int64_t line,
                           std::vector<std::string>& out) const {
  if (frame.values.size() != channels()) {
    out.push_back(
        Format(MessageError{line, "/values", fmt::format("an array of {} numbers", channels()),
                            fmt::format("an array of {}", frame.values.size())}));
    return false;
  }
  if (frames() > 0 && !(frame.time > last_time)) {
    out.push_back(Format(MessageError{line, "/time", fmt::format("a time after {:.17g}", last_time),
                                      fmt::format("{:.17g}", frame.time)}));
    return false;
  }
  return true;
}

PredictorSession::PredictorSession(std::string id, std::shared_ptr<const PredictorModel> model)
    : id_(std::move(id)),
      model_(std::move(model)),
      // The learner owns a copy of the tree: the shared model stays immutable.
      learner_(io::MakeLearner(model_->model, false)) {}

bool PredictorSession::Push(const AssistFrame& frame, int64_t line, std::vector<std::string>& out) {
  if (!Accepts(frame, last_time_, line, out)) return false;
  assist::LearnerUpdate u;
  try {
    u = learner_->Push(Eigen::Map<const Eigen::VectorXd>(
        frame.values.data(), static_cast<Eigen::Index>(frame.values.size())));
  } catch (const InvalidArgument& e) {
    out.push_back(Format(MessageError{line, "/values", "a frame the predictor accepts", e.what()}));
    return false;
  }
  ++frames_;
  last_time_ = frame.time;
  PredictionMessage m;
  m.time_s = frame.time;
  m.frame = u.frame;
  m.node = u.current;
  const auto& nodes = learner_->tree().nodes();
  if (u.current >= 0 && static_cast<size_t>(u.current) < nodes.size()) {
    m.label = nodes[static_cast<size_t>(u.current)].label;
  }
  m.next = u.next;
  m.p_next = u.p_next;
  m.values = frame.values;
  if (u.prediction) {
    const assist::Prediction& p = *u.prediction;
    m.has_prediction = true;
    m.state = p.state;
    m.primitive = p.primitive;
    m.mean.assign(p.mean.data(), p.mean.data() + p.mean.size());
    m.covariance.resize(static_cast<size_t>(p.covariance.rows()));
    for (Eigen::Index r = 0; r < p.covariance.rows(); ++r) {
      auto& row = m.covariance[static_cast<size_t>(r)];
      for (Eigen::Index c = 0; c < p.covariance.cols(); ++c) row.push_back(p.covariance(r, c));
    }
  }
  out.push_back(Format(m));
  return true;
}

}  // namespace apprentice::serve
