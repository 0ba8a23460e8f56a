// SPDX-License-Identifier: Apache-2.0
#pragma once

/// @file
/// The model files of one kind in a models DIR (docs/serve.md section 8),
/// shared by the predictor and the recogniser registries: every regular file
/// DIR/NAME.json (not in subfolders) whose model kind is the registry's, each
/// loaded once and shared read-only. Other JSON files are skipped; a file of
/// the kind that does not load is kept as an error for the session that asks
/// for it.

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace apprentice::serve {

/// Calls `load(name, file)` for every DIR/NAME.json of model kind `kind`; the
/// Error it throws is kept in `errors` under NAME.
/// @throws IoError when `root` cannot be listed.
void ScanModelFiles(const std::string& root, std::string_view kind,
                    const std::function<void(const std::string&, const std::string&)>& load,
                    std::map<std::string, std::string, std::less<>>& errors);

/// Throws the InvalidArgument of a name not served: the file's load error, or
/// the names served (`what`: "predictor" or "recognizer").
[[noreturn]] void ThrowNotServed(std::string_view what, std::string_view kind,
                                 std::string_view name,
                                 const std::map<std::string, std::string, std::less<>>& errors,
                                 const std::vector<std::string>& served);

template <class Model>
class ModelFiles {
 public:
  using Loader =
      std::function<std::shared_ptr<const Model>(const std::string& name, const std::string& file)>;

  /// @throws IoError when `root` cannot be listed.
  ModelFiles(const std::string& root, std::string_view kind, std::string what, const Loader& load)
      : kind_(kind), what_(std::move(what)) {
    ScanModelFiles(
        root, kind,
        [&](const std::string& name, const std::string& file) { models_[name] = load(name, file); },
        errors_);
  }

  /// @throws InvalidArgument naming the models served, or the file's error.
  std::shared_ptr<const Model> Find(std::string_view name) const {
    if (const auto it = models_.find(name); it != models_.end()) return it->second;
    ThrowNotServed(what_, kind_, name, errors_, names());
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : models_) out.push_back(entry.first);
    return out;
  }
  /// The files of the kind that do not load, each with its error.
  const std::map<std::string, std::string, std::less<>>& errors() const { return errors_; }

 private:
  std::string kind_, what_;
  std::map<std::string, std::shared_ptr<const Model>, std::less<>> models_;
  std::map<std::string, std::string, std::less<>> errors_;
};

}  // namespace apprentice::serve
