// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/dataset.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <random>
#include <set>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/shuffle.h"

namespace apprentice {

Dataset::Dataset(std::string name, std::vector<StreamDefinition> streams,
                 std::map<std::string, LabelVocabulary> vocabularies,
                 std::vector<Demonstration> demonstrations)
    : name_(std::move(name)),
      streams_(std::move(streams)),
      vocabularies_(std::move(vocabularies)),
      demonstrations_(std::move(demonstrations)) {
  std::set<std::string> stream_names;
  for (const auto& s : streams_) {
    if (s.name.empty()) throw InvalidArgument("dataset: a stream has an empty name");
    if (!stream_names.insert(s.name).second) {
      throw InvalidArgument(fmt::format("dataset: stream \"{}\" is defined twice", s.name));
    }
  }
  for (size_t i = 0; i < demonstrations_.size(); ++i) {
    const Demonstration& d = demonstrations_[i];
    if (d.id.empty())
      throw InvalidArgument(fmt::format("dataset: demonstration {} has an empty id", i));
    if (!index_.emplace(d.id, i).second) {
      throw InvalidArgument(
          fmt::format("dataset: demonstration id \"{}\" appears twice, expected unique ids", d.id));
    }
    if (d.streams.size() != streams_.size()) {
      throw InvalidArgument(fmt::format("dataset: demonstration \"{}\" has {} streams, expected {}",
                                        d.id, d.streams.size(), streams_.size()));
    }
    for (size_t k = 0; k < streams_.size(); ++k) {
      const auto& [sname, series] = d.streams[k];
      if (sname != streams_[k].name) {
        throw InvalidArgument(
            fmt::format("dataset: demonstration \"{}\" stream {} is \"{}\", expected \"{}\"", d.id,
                        k, sname, streams_[k].name));
      }
      if (series.channels() != streams_[k].channels) {
        throw InvalidArgument(fmt::format(
            "dataset: demonstration \"{}\" stream \"{}\" has channels other than the declared ones",
            d.id, sname));
      }
    }
    for (const auto& [level, track] : d.labels) {
      auto v = vocabularies_.find(level);
      if (v == vocabularies_.end()) {
        throw InvalidArgument(fmt::format(
            "dataset: demonstration \"{}\" has labels at level \"{}\", which has no vocabulary",
            d.id, level));
      }
      if (d.streams.empty() || track.num_frames() != d.primary_stream().num_frames()) {
        throw InvalidArgument(
            fmt::format("dataset: demonstration \"{}\" level \"{}\" labels {} frames, expected {} "
                        "(primary stream)",
                        d.id, level, track.num_frames(),
                        d.streams.empty() ? 0 : d.primary_stream().num_frames()));
      }
      track.CheckIds(v->second.size());
    }
  }
}

const LabelVocabulary& Dataset::vocabulary(const std::string& level) const {
  auto it = vocabularies_.find(level);
  if (it != vocabularies_.end()) return it->second;
  std::string known;
  for (const auto& [l, v] : vocabularies_) known += (known.empty() ? "" : ", ") + l;
  throw InvalidArgument(fmt::format("no label level \"{}\", expected one of: {}", level,
                                    known.empty() ? "(none)" : known));
}

std::optional<size_t> Dataset::Find(std::string_view id) const {
  auto it = index_.find(id);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> Dataset::subjects() const {
  std::set<std::string> s;
  for (const auto& d : demonstrations_) {
    if (!d.subject.empty()) s.insert(d.subject);
  }
  return {s.begin(), s.end()};
}

std::vector<size_t> Dataset::Filter(const DemonstrationFilter& filter) const {
  std::optional<std::pair<std::string, int32_t>> label;
  if (filter.has_label) {
    label.emplace(filter.has_label->first,
                  vocabulary(filter.has_label->first).Id(filter.has_label->second));
  }
  std::vector<size_t> out;
  for (size_t i = 0; i < demonstrations_.size(); ++i) {
    const Demonstration& d = demonstrations_[i];
    if (filter.subject && d.subject != *filter.subject) continue;
    bool ok = true;
    for (const auto& [key, value] : filter.metadata) {
      const std::string* v = d.FindMetadata(key);
      if (v == nullptr || *v != value) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    if (label) {
      const LabelTrack* track = d.FindLabels(label->first);
      if (track == nullptr || std::find(track->labels().begin(), track->labels().end(),
                                        label->second) == track->labels().end()) {
        continue;
      }
    }
    out.push_back(i);
  }
  return out;
}

Dataset Dataset::Subset(std::span<const size_t> indices) const {
  std::vector<Demonstration> picked;
  picked.reserve(indices.size());
  for (size_t i : indices) {
    if (i >= demonstrations_.size()) {
      throw InvalidArgument(
          fmt::format("Dataset::Subset: index {} outside [0, {})", i, demonstrations_.size()));
    }
    picked.push_back(demonstrations_[i]);
  }
  return Dataset(name_, streams_, vocabularies_, std::move(picked));
}

namespace {

std::vector<Fold> GroupFolds(const Dataset& dataset,
                             const std::map<std::string, std::vector<size_t>>& groups,
                             const std::string& prefix) {
  if (groups.size() < 2) {
    throw InvalidArgument(
        fmt::format("protocol needs at least two {}s, found {}", prefix, groups.size()));
  }
  std::vector<Fold> folds;
  for (const auto& [key, members] : groups) {
    Fold f;
    f.name = prefix + " " + key;
    f.test = members;
    for (size_t i = 0; i < dataset.size(); ++i) {
      if (!std::binary_search(members.begin(), members.end(), i)) f.train.push_back(i);
    }
    folds.push_back(std::move(f));
  }
  return folds;
}

}  // namespace

std::vector<Fold> MakeFolds(const Dataset& dataset, std::string_view protocol,
                            const FoldOptions& options) {
  if (protocol == "louo") {
    std::map<std::string, std::vector<size_t>> groups;
    for (size_t i = 0; i < dataset.size(); ++i) {
      if (dataset[i].subject.empty()) {
        throw InvalidArgument(
            fmt::format("louo: demonstration \"{}\" has no subject", dataset[i].id));
      }
      groups[dataset[i].subject].push_back(i);
    }
    return GroupFolds(dataset, groups, "subject");
  }
  if (protocol == "loso") {
    // Trials are grouped numerically (trial 2 before trial 10).
    std::map<int32_t, std::vector<size_t>> by_trial;
    for (size_t i = 0; i < dataset.size(); ++i) {
      if (!dataset[i].trial) {
        throw InvalidArgument(
            fmt::format("loso: demonstration \"{}\" has no trial index", dataset[i].id));
      }
      by_trial[*dataset[i].trial].push_back(i);
    }
    if (by_trial.size() < 2) {
      throw InvalidArgument(
          fmt::format("protocol needs at least two trials, found {}", by_trial.size()));
    }
    std::vector<Fold> folds;
    for (const auto& [trial, members] : by_trial) {
      Fold f;
      f.name = fmt::format("trial {}", trial);
      f.test = members;
      for (size_t i = 0; i < dataset.size(); ++i) {
        if (!std::binary_search(members.begin(), members.end(), i)) f.train.push_back(i);
      }
      folds.push_back(std::move(f));
    }
    return folds;
  }
  if (protocol.starts_with("kfold:")) {
    std::string_view k_text = protocol.substr(6);
    int64_t k = 0;
    auto [p, ec] = std::from_chars(k_text.data(), k_text.data() + k_text.size(), k);
    if (ec != std::errc() || p != k_text.data() + k_text.size() || k < 2) {
      throw InvalidArgument(
          fmt::format("protocol \"{}\": expected kfold:K with an integer K ≥ 2", protocol));
    }
    if (static_cast<size_t>(k) > dataset.size()) {
      throw InvalidArgument(
          fmt::format("protocol \"{}\": {} folds for {} demonstrations, expected K ≤ {}", protocol,
                      k, dataset.size(), dataset.size()));
    }
    // Strata in sorted key order; each stratum shuffled, then dealt round-robin
    // continuing across strata, so every fold gets a near-equal share of each.
    std::map<std::string, std::vector<size_t>> strata;
    for (size_t i = 0; i < dataset.size(); ++i) {
      const std::string* key =
          options.stratify_by.empty() ? nullptr : dataset[i].FindMetadata(options.stratify_by);
      strata[key ? *key : std::string()].push_back(i);
    }
    std::mt19937_64 rng(options.seed);
    std::vector<std::vector<size_t>> tests(static_cast<size_t>(k));
    size_t next = 0;
    for (auto& [key, members] : strata) {
      Shuffle(members, rng);
      for (size_t i : members) tests[next++ % tests.size()].push_back(i);
    }
    std::vector<Fold> folds;
    for (size_t f = 0; f < tests.size(); ++f) {
      Fold fold;
      fold.name = fmt::format("fold {}", f + 1);
      std::sort(tests[f].begin(), tests[f].end());
      fold.test = tests[f];
      for (size_t i = 0; i < dataset.size(); ++i) {
        if (!std::binary_search(tests[f].begin(), tests[f].end(), i)) fold.train.push_back(i);
      }
      folds.push_back(std::move(fold));
    }
    return folds;
  }
  throw InvalidArgument(
      fmt::format("unknown protocol \"{}\", expected kfold:K, louo or loso", protocol));
}

DatasetSummary Summarize(const Dataset& dataset) {
  DatasetSummary s;
  s.name = dataset.name();
  s.demonstrations = static_cast<int64_t>(dataset.size());
  s.subjects = static_cast<int64_t>(dataset.subjects().size());
  s.streams = dataset.streams();
  for (const auto& [level, vocab] : dataset.vocabularies()) {
    LevelSummary ls;
    ls.level = level;
    for (const auto& name : vocab.names()) ls.labels.push_back(LabelSummary{name, 0, 0, 0.0});
    s.levels.push_back(std::move(ls));
  }
  for (const Demonstration& d : dataset.demonstrations()) {
    for (const auto& [name, series] : d.streams) {
      const auto& f = series.frames();
      s.missing_values += f.size() - static_cast<int64_t>((f.array() == f.array()).count());
    }
    if (d.streams.empty()) continue;
    const TimeSeries& primary = d.primary_stream();
    s.frames += primary.num_frames();
    s.duration_s += primary.duration();
    for (LevelSummary& ls : s.levels) {
      const LabelTrack* track = d.FindLabels(ls.level);
      if (track == nullptr) {
        ls.unlabelled_frames += primary.num_frames();
        continue;
      }
      for (const Segment& seg : Segments::FromTrack(*track)) {
        LabelSummary& lab = ls.labels[static_cast<size_t>(seg.label)];
        lab.segments += 1;
        lab.frames += seg.length();
        lab.seconds += primary.Time(seg.end) - primary.Time(seg.start);
        ls.labelled_frames += seg.length();
      }
      ls.unlabelled_frames += track->num_frames();
    }
  }
  for (LevelSummary& ls : s.levels) {
    // unlabelled_frames accumulated all frames of labelled demonstrations above;
    // subtract the labelled ones once, here.
    ls.unlabelled_frames -= ls.labelled_frames;
  }
  // Each demonstration's span is finite (the readers refuse one that is not),
  // but their sum may still overflow: the same verdict for the text and the
  // JSON summary (issue 15), naming the dataset.
  bool finite = std::isfinite(s.duration_s);
  for (const LevelSummary& ls : s.levels) {
    for (const LabelSummary& lab : ls.labels) finite = finite && std::isfinite(lab.seconds);
  }
  if (!finite) {
    ThrowInputError(Location{.file = dataset.name()},
                    "the demonstrations' durations sum to more than the largest finite number of "
                    "seconds, expected a total duration that is a finite number");
  }
  return s;
}

}  // namespace apprentice
