// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// One stream's decoder state for `apprentice serve`, without any I/O: a
/// pbd::LiveSegmenter over an object's models (loaded once by ModelRegistry
/// and shared read-only by every session of that object) that turns client
/// frames into the server messages of protocol.h, sending only what changed.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "apprentice/core/reporter.h"
#include "apprentice/pbd/action_plan.h"
#include "apprentice/pbd/live.h"
#include "apprentice/pbd/system.h"
#include "apprentice/serve/protocol.h"

namespace apprentice::serve {

/// An object's trained models with everything a session needs.
struct ObjectModels {
  std::string name;
  pbd::ObjectSpec spec;
  pbd::Workbench workbench;
  pbd::ObjectSystem trained;
  primitives::Thresholds thresholds;
  /// pbd live's defaults with the information system's stream settings.
  pbd::LiveOptions live;
};

/// The objects of an information system, loaded once at start.
class ModelRegistry {
 public:
  /// Opens the information system at `root` and loads every object's
  /// trained models. An object that is not trained stays unavailable (its
  /// error is kept for the session asking for it). A folder without
  /// information-system.json serves no object (it may hold model files only:
  /// serve::RequireServable refuses a DIR that serves nothing).
  /// @throws InputError when `root` is not a folder, InputError / IoError as
  ///   OpenInformationSystem.
  explicit ModelRegistry(const std::string& root, Reporter* reporter = nullptr);
  /// The models of `object`. @throws InvalidArgument naming the objects
  ///   served, or the object's load error when it is not trained.
  std::shared_ptr<const ObjectModels> Find(std::string_view object) const;
  /// The names of the objects served (trained), in information-system order.
  std::vector<std::string> objects() const;
  /// The objects not served, each with its load error.
  const std::map<std::string, std::string, std::less<>>& errors() const { return errors_; }

 private:
  std::map<std::string, std::shared_ptr<const ObjectModels>, std::less<>> models_;
  std::map<std::string, std::string, std::less<>> errors_;
  std::vector<std::string> order_;
};

/// A decoder session. Not thread-safe: one thread (or strand) at a time.
class Session {
 public:
  /// @throws InvalidArgument for a variant the object does not have (naming
  ///   its variants).
  Session(std::string id, std::shared_ptr<const ObjectModels> models, std::string variant = {});

  const std::string& id() const { return id_; }
  const ObjectModels& models() const { return *models_; }
  const std::string& variant() const { return variant_; }
  Welcome welcome(int64_t queue_limit) const;

  /// Decodes one frame (message or line number `line`) and appends the
  /// server messages it produced to `out`: primitive changes, probabilities
  /// when a window was segmented, committed operations and the plan when it
  /// changed. A frame the decoder refuses (out of time order, ...) appends
  /// one error message, changes nothing, and returns false.
  bool Push(const primitives::RawFrame& frame, int64_t line, std::vector<std::string>& out);
  /// Ends the stream (once; later calls do nothing and return the same plan):
  /// the operations still undecided are committed and announced, then the
  /// final plan message is appended. nullopt when no frame was decoded.
  const std::optional<pbd::ActionPlan>& Finish(std::optional<double> end_s,
                                               std::vector<std::string>& out);

  int64_t frames() const { return frames_; }
  int64_t operations() const { return static_cast<int64_t>(live_.committed().size()); }
  bool finished() const { return finished_; }
  const pbd::LiveSegmenter& live() const { return live_; }

 private:
  void Announce(const std::vector<pbd::SegmentedOperation>& committed, double now,
                std::vector<std::string>& out) const;

  std::string id_;
  std::shared_ptr<const ObjectModels> models_;
  std::string variant_;
  pbd::LiveSegmenter live_;
  int64_t frames_ = 0;
  double last_time_ = 0;
  int64_t segmentations_ = 0;
  bool finished_ = false;
  std::optional<pbd::ActionPlan> plan_;
};

/// A file name for a session's plan that no client text reaches unescaped:
/// "<id>-<object>.plan.json" with every byte outside [A-Za-z0-9_-] of the
/// object name replaced by '_' and the name cut at 64 bytes.
std::string PlanFileName(const std::string& session, const std::string& object);

}  // namespace apprentice::serve
