// SPDX-License-Identifier: Apache-2.0
#include "apprentice/serve/session.h"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "apprentice/core/error.h"
#include "apprentice/pbd/information_system.h"

namespace apprentice::serve {

ModelRegistry::ModelRegistry(const std::string& root, Reporter* reporter) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(root)) {
    ThrowInputError({.file = root}, "expected a models folder, found none");
  }
  // A DIR without an information system serves no object: it may hold model
  // files only (primitive trees, recognisers); RequireServable decides.
  if (!fs::is_regular_file(fs::path(root) / pbd::kInformationSystemFile)) return;
  const pbd::InformationSystem system = pbd::OpenInformationSystem(root, reporter);
  for (const pbd::ObjectEntry& entry : system.objects) {
    const std::string& name = entry.spec.name;
    try {
      auto m = std::make_shared<ObjectModels>();
      m->name = name;
      m->spec = entry.spec;
      m->workbench = system.workbench;
      m->trained = pbd::LoadObjectSystem(system, entry);
      m->thresholds = system.config.thresholds;
      m->live.streams = system.config.streams;
      m->live.streams.stream_files.clear();
      pbd::Validate(m->live);
      models_[name] = std::move(m);
      order_.push_back(name);
    } catch (const Error& e) {
      // Kept for the session asking for this object; the others are served.
      errors_[name] = e.what();
    }
  }
}

std::shared_ptr<const ObjectModels> ModelRegistry::Find(std::string_view object) const {
  if (const auto it = models_.find(object); it != models_.end()) return it->second;
  if (const auto it = errors_.find(object); it != errors_.end()) {
    throw InvalidArgument(fmt::format("object \"{}\" is not served: {}", object, it->second));
  }
  throw InvalidArgument(
      fmt::format("no object {}, expected one of {}", QuoteFound(object), fmt::join(order_, ", ")));
}

std::vector<std::string> ModelRegistry::objects() const { return order_; }

Session::Session(std::string id, std::shared_ptr<const ObjectModels> models, std::string variant)
    : id_(std::move(id)),
      models_(std::move(models)),
      variant_(std::move(variant)),
      // The decoder shares the object's immutable models (aliasing pointers
      // that keep the ObjectModels alive): a session costs its decoder
      // state only, not a copy of the models.
      live_(std::shared_ptr<const pbd::ObjectModel>(models_, &models_->trained.model),
            std::shared_ptr<const pbd::ObjectSpec>(models_, &models_->spec),
            std::shared_ptr<const pbd::Workbench>(models_, &models_->workbench),
            models_->thresholds, [&] {
              pbd::LiveOptions o = models_->live;
              o.variant = variant_;
              return o;
            }()) {}

Welcome Session::welcome(int64_t queue_limit) const {
  return Welcome{id_,
                 models_->name,
                 variant_,
                 models_->trained.model.operations(),
                 live_.streams().stream_names(),
                 queue_limit};
}

void Session::Announce(const std::vector<pbd::SegmentedOperation>& committed, double now,
                       std::vector<std::string>& out) const {
  if (committed.empty()) return;
  const auto& codes = models_->trained.model.operations();
  for (const auto& op : committed) {
    out.push_back(Format(Operation{now, codes[static_cast<size_t>(op.operation)], op.location,
                                   op.start_s, op.score}));
  }
  Plan plan{.time_s = now};
  for (const auto& s : live_.RunningPlan()) plan.steps.push_back({s.operation, s.location});
  out.push_back(Format(plan));
}

bool Session::Push(const primitives::RawFrame& frame, int64_t line, std::vector<std::string>& out) {
  if (finished_) {
    out.push_back(Format(MessageError{line, "", "no frame after the end", "a frame"}));
    return false;
  }
  if (frames_ > 0 && !(frame.time > last_time_)) {
    out.push_back(Format(MessageError{line, "/time", fmt::format("a time after {}", last_time_),
                                      fmt::format("{}", frame.time)}));
    return false;
  }
  const std::vector<pbd::SegmentedOperation>* committed = nullptr;
  try {
    committed = &live_.Push(frame);
  } catch (const InvalidArgument& e) {
    // A rejected frame changes nothing (LiveSegmenter::Push).
    out.push_back(Format(MessageError{line, "", "a frame the decoder accepts", e.what()}));
    return false;
  }
  ++frames_;
  last_time_ = frame.time;
  const primitives::StreamingPrimitives& streams = live_.streams();
  if (!streams.update().events.empty()) {
    Primitives p{.time_s = frame.time};
    for (const primitives::LiveEvent& e : streams.update().events) {
      p.changes.push_back({streams.stream_names()[static_cast<size_t>(e.stream)],
                           streams.vocabulary(e.stream).Name(e.event.symbol), e.event.time});
    }
    out.push_back(Format(p));
  }
  if (live_.segmentations() != segmentations_) {
    segmentations_ = live_.segmentations();
    const Eigen::MatrixXd& fit = live_.last_segmentation().transition_fit;
    if (fit.cols() > 0) {
      Probabilities p{.time_s = frame.time,
                      .window_end_s = streams.complete_until(),
                      .operations = models_->trained.model.operations()};
      for (Eigen::Index i = 0; i < fit.rows(); ++i) p.values.push_back(fit(i, fit.cols() - 1));
      out.push_back(Format(p));
    }
  }
  Announce(*committed, frame.time, out);
  return true;
}

const std::optional<pbd::ActionPlan>& Session::Finish(std::optional<double> end_s,
                                                      std::vector<std::string>& out) {
  if (finished_) return plan_;
  finished_ = true;
  if (frames_ == 0) return plan_;
  // An end before the last frame would be refused by StreamingPrimitives::Finish:
  // the stream then ends at its last frame (docs/serve.md section 2).
  if (end_s && !(*end_s >= last_time_)) end_s.reset();
  const double now = end_s.value_or(last_time_);
  Announce(live_.Finish(end_s), now, out);
  plan_ = pbd::LivePlan(live_, models_->spec, models_->trained.confusion.counts);
  Plan plan{
      .time_s = now, .final = true, .process = plan_->process, .confidence = plan_->confidence};
  for (const auto& s : live_.RunningPlan()) plan.steps.push_back({s.operation, s.location});
  out.push_back(Format(plan));
  return plan_;
}

std::string PlanFileName(const std::string& session, const std::string& object) {
  std::string safe;
  for (char c : object.substr(0, 64)) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    safe += ok ? c : '_';
  }
  return fmt::format("{}-{}.plan.json", session, safe);
}

}  // namespace apprentice::serve
