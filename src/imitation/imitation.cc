// SPDX-License-Identifier: Apache-2.0
#include "apprentice/imitation/imitation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/core/glob.h"
#include "apprentice/core/parallel.h"
#include "apprentice/core/quantile.h"
#include "apprentice/generate/gmr.h"
#include "apprentice/signal/resample.h"

namespace apprentice::imitation {
namespace {

using GaussianHmm = models::Hmm<models::GaussianDiagEmission>;

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool ValidName(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '-';
  });
}

// The alternatives of a pattern ("a*|b*").
std::vector<std::string_view> Alternatives(std::string_view pattern) {
  std::vector<std::string_view> out;
  for (size_t start = 0;;) {
    const size_t bar = pattern.find('|', start);
    out.push_back(pattern.substr(start, bar == std::string_view::npos ? bar : bar - start));
    if (bar == std::string_view::npos) return out;
    start = bar + 1;
  }
}

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "(none)" : out;
}

ConstFramesView View(const FrameMatrix& m) { return ConstFramesView(m.data(), m.rows(), m.cols()); }

Subset AllOf(size_t modalities) { return static_cast<Subset>((1u << modalities) - 1); }

const ModalityValue* FindValue(const std::vector<ModalityValue>& values, const std::string& name) {
  for (const auto& v : values) {
    if (v.modality == name) return &v;
  }
  return nullptr;
}

}  // namespace

// --- modalities ------------------------------------------------------------------

std::vector<ModalitySpec> ParseModalities(std::string_view text) {
  std::vector<ModalitySpec> out;
  if (Trim(text).empty()) return out;
  for (size_t start = 0;;) {
    const size_t comma = text.find(',', start);
    const std::string_view entry =
        Trim(text.substr(start, comma == std::string_view::npos ? comma : comma - start));
    const size_t eq = entry.find('=');
    if (eq == std::string_view::npos) {
      throw InvalidArgument(fmt::format(
          "--modalities entry '{}': expected NAME=GLOB (e.g. hand='hand_*'), found no '='", entry));
    }
    const std::string_view name = Trim(entry.substr(0, eq));
    std::string_view pattern = Trim(entry.substr(eq + 1));
    if (pattern.size() >= 2 && (pattern.front() == '\'' || pattern.front() == '"') &&
        pattern.back() == pattern.front()) {
      pattern = pattern.substr(1, pattern.size() - 2);
    }
    if (!ValidName(name)) {
      throw InvalidArgument(fmt::format(
          "--modalities entry '{}': expected a modality name of letters, digits, '_', '.' or '-', "
          "found '{}'",
          entry, name));
    }
    for (std::string_view alt : Alternatives(pattern)) {
      if (alt.empty()) {
        throw InvalidArgument(fmt::format(
            "--modalities entry '{}': expected a non-empty glob (alternatives joined by '|')",
            entry));
      }
    }
    for (const auto& s : out) {
      if (s.name == name) {
        throw InvalidArgument(
            fmt::format("--modalities: modality '{}' is named twice, expected unique names", name));
      }
    }
    out.push_back({std::string(name), std::string(pattern)});
    if (out.size() > kMaxModalities) {
      throw InvalidArgument(
          fmt::format("--modalities: expected at most {} modalities, found more", kMaxModalities));
    }
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<Modality> ResolveModalities(std::span<const StreamDefinition> streams,
                                        std::span<const ModalitySpec> specs) {
  if (streams.empty()) throw InvalidArgument("the dataset has no stream, expected at least one");
  std::vector<Modality> out;
  if (specs.empty()) {
    Modality m{.name = streams.front().name, .stream = streams.front().name};
    for (const auto& c : streams.front().channels) {
      m.channels.push_back(c.name);
      m.pattern += (m.pattern.empty() ? "" : "|") + c.name;  // the exact channels, re-resolvable
    }
    out.push_back(std::move(m));
    return out;
  }
  std::map<std::string, std::string> owner;  // "stream/channel" -> modality
  for (const auto& spec : specs) {
    Modality m{.name = spec.name, .pattern = spec.pattern};
    std::vector<std::string> found;  // "stream/channel"
    const std::vector<std::string_view> alts = Alternatives(spec.pattern);
    for (const auto& stream : streams) {
      for (const auto& c : stream.channels) {
        if (std::none_of(alts.begin(), alts.end(),
                         [&](std::string_view a) { return MatchGlob(a, c.name); })) {
          continue;
        }
        found.push_back(stream.name + "/" + c.name);
        if (m.stream.empty()) m.stream = stream.name;
        if (m.stream != stream.name) {
          throw InvalidArgument(fmt::format(
              "modality {} ('{}') matches channels of two streams ({} and {}: {}), expected all "
              "its channels in one stream (split it into one modality per stream)",
              m.name, spec.pattern, m.stream, stream.name, Join(found)));
        }
        m.channels.push_back(c.name);
        const std::string key = stream.name + "/" + c.name;
        if (auto it = owner.find(key); it != owner.end()) {
          throw InvalidArgument(
              fmt::format("channel {} of stream {} is matched by modalities {} and {}, expected "
                          "each channel in at most one modality",
                          c.name, stream.name, it->second, m.name));
        }
        owner.emplace(key, m.name);
      }
    }
    // Every alternative must match something: a misspelt channel name in
    // "hand_x|hand_w" is an error, not a silently smaller modality.
    for (std::string_view alt : alts) {
      bool any = false;
      for (const auto& stream : streams) {
        for (const auto& c : stream.channels) any = any || MatchGlob(alt, c.name);
      }
      if (!any) {
        m.channels.clear();
        m.pattern = std::string(alt);
        break;
      }
    }
    if (m.channels.empty()) {
      std::vector<std::string> all;
      for (const auto& stream : streams) {
        for (const auto& c : stream.channels) all.push_back(c.name);
      }
      if (all.size() > 12) {
        all.resize(12);
        all.push_back("...");
      }
      throw InvalidArgument(
          fmt::format("modality {}: '{}' matches no channel, expected a glob over the channels: {}",
                      m.name, m.pattern, Join(all)));
    }
    out.push_back(std::move(m));
  }
  return out;
}

// --- options ---------------------------------------------------------------------

std::string_view ToString(RejectionRule rule) {
  return rule == RejectionRule::kMargin ? "margin" : "likelihood";
}

RejectionRule ParseRejectionRule(std::string_view name) {
  if (name == "margin") return RejectionRule::kMargin;
  if (name == "likelihood") return RejectionRule::kLikelihood;
  throw InvalidArgument(
      fmt::format("rejection rule '{}': expected margin or likelihood", std::string(name)));
}

void Validate(const FitOptions& o) {
  if (o.label_key.empty()) throw InvalidArgument("label key: expected a metadata key, found \"\"");
  if (o.frames < 2 || o.frames > 100000) {
    throw InvalidArgument(
        fmt::format("frames: expected an integer in [2, 100000], found {}", o.frames));
  }
  if (!(o.pca_variance > 0 && o.pca_variance <= 1)) {
    throw InvalidArgument(
        fmt::format("PCA variance: expected a fraction in (0, 1], found {}", o.pca_variance));
  }
  if (o.min_states < 1 || o.max_states < o.min_states || o.max_states > 1000) {
    throw InvalidArgument(fmt::format("states: expected 1 <= MIN <= MAX <= 1000, found {}..{}",
                                      o.min_states, o.max_states));
  }
  if (o.max_states > o.frames) {
    throw InvalidArgument(
        fmt::format("states: expected at most as many states as frames ({}), found {}", o.frames,
                    o.max_states));
  }
  if (o.max_jump < 1) throw InvalidArgument("max jump: expected >= 1");
  if (o.restarts < 1 || o.restarts > 1000) {
    throw InvalidArgument(
        fmt::format("restarts: expected an integer in [1, 1000], found {}", o.restarts));
  }
  if (!(o.relative_variance_floor > 0 && o.relative_variance_floor < 1)) {
    throw InvalidArgument(
        fmt::format("relative variance floor: expected a value in (0, 1), found {}",
                    o.relative_variance_floor));
  }
  if (!(o.reject_quantile >= 0 && o.reject_quantile < 1)) {
    throw InvalidArgument(
        fmt::format("rejection quantile: expected a value in [0, 1), found {}", o.reject_quantile));
  }
  for (const auto* list : {&o.sigma_min, &o.sigma_max}) {
    for (const auto& v : *list) {
      if (!(std::isfinite(v.value) && v.value >= 0)) {
        throw InvalidArgument(fmt::format(
            "sigma of modality {}: expected a finite value >= 0, found {}", v.modality, v.value));
      }
    }
  }
}

void Validate(const FitOptions& o, std::span<const Modality> modalities) {
  Validate(o);
  for (const auto* list : {&o.sigma_min, &o.sigma_max}) {
    for (const auto& v : *list) {
      if (std::none_of(modalities.begin(), modalities.end(),
                       [&](const Modality& m) { return m.name == v.modality; })) {
        std::vector<std::string> known;
        for (const auto& m : modalities) known.push_back(m.name);
        throw InvalidArgument(
            fmt::format("sigma of modality '{}': no such modality, expected one of: {}", v.modality,
                        Join(known)));
      }
    }
  }
}

// --- the model -------------------------------------------------------------------

Eigen::Index DimensionOffset(const GestureModel& g, size_t m) {
  Eigen::Index offset = 0;
  for (size_t k = 0; k < m; ++k) offset += g.pca[k].num_components();
  return offset;
}

Subset FullSubset(const ImitationModel& model) { return AllOf(model.modalities.size()); }

Subset SubsetOf(const ImitationModel& model, std::span<const std::string> names) {
  if (names.empty()) return FullSubset(model);
  Subset s = 0;
  for (const auto& name : names) {
    size_t m = 0;
    while (m < model.modalities.size() && model.modalities[m].name != name) ++m;
    if (m == model.modalities.size()) {
      std::vector<std::string> known;
      for (const auto& mod : model.modalities) known.push_back(mod.name);
      throw InvalidArgument(
          fmt::format("modality '{}' is not in the model, expected one of: {}", name, Join(known)));
    }
    s |= 1u << m;
  }
  return s;
}

std::string SubsetName(const ImitationModel& model, Subset subset) {
  std::string out;
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    if (subset & (1u << m)) out += (out.empty() ? "" : "+") + model.modalities[m].name;
  }
  return out;
}

namespace {

// The checks of Validate; `where` names the member being checked when one throws.
void CheckModel(const ImitationModel& model, MemberProblem& where) {
  const size_t nm = model.modalities.size();
  where.member = "modalities";
  if (nm == 0 || nm > kMaxModalities) {
    throw InvalidArgument(
        fmt::format("modalities: expected 1 to {} modalities, found {}", kMaxModalities, nm));
  }
  where.member = "label_key";
  if (model.label_key.empty()) throw InvalidArgument("label_key: expected a metadata key");
  where.member = "frames";
  if (model.frames < 2) {
    throw InvalidArgument(fmt::format("frames: expected >= 2, found {}", model.frames));
  }
  where.member = "reject_quantile";
  if (!(model.reject_quantile >= 0 && model.reject_quantile < 1)) {
    throw InvalidArgument(fmt::format("reject_quantile: expected a value in [0, 1), found {}",
                                      model.reject_quantile));
  }
  where.member = "modalities";
  for (size_t m = 0; m < nm; ++m) {
    where.index = static_cast<std::ptrdiff_t>(m);
    const Modality& mod = model.modalities[m];
    for (size_t k = 0; k < m; ++k) {
      if (model.modalities[k].name == mod.name) {
        throw InvalidArgument(fmt::format("modality {}: the name is used twice", mod.name));
      }
    }
    if (mod.channels.empty()) {
      throw InvalidArgument(fmt::format("modality {}: expected at least one channel", mod.name));
    }
    if (!(mod.sigma_min >= 0 && mod.sigma_min < mod.sigma_max && std::isfinite(mod.sigma_max))) {
      throw InvalidArgument(
          fmt::format("modality {}: expected 0 <= sigma_min < sigma_max (finite), found {} and {}",
                      mod.name, mod.sigma_min, mod.sigma_max));
    }
  }
  where.member = "gestures";
  where.index = std::nullopt;
  if (model.gestures.empty()) throw InvalidArgument("gestures: expected at least one gesture");
  for (size_t g = 0; g < model.gestures.size(); ++g) {
    where.index = static_cast<std::ptrdiff_t>(g);
    const GestureModel& gm = model.gestures[g];
    for (size_t k = 0; k < g; ++k) {
      if (model.gestures[k].name == gm.name) {
        throw InvalidArgument(fmt::format("gesture {}: the name is used twice", gm.name));
      }
    }
    if (gm.pca.size() != nm) {
      throw InvalidArgument(fmt::format("gesture {}: expected {} PCAs (one per modality), found {}",
                                        gm.name, nm, gm.pca.size()));
    }
    for (size_t m = 0; m < nm; ++m) {
      signal::Validate(gm.pca[m]);
      if (gm.pca[m].whiten) {
        throw InvalidArgument(fmt::format(
            "gesture {}: PCA of modality {} is whitened, expected whiten false (the scores keep "
            "the modality's unit, which sigma_min, sigma_max and the residual density assume)",
            gm.name, model.modalities[m].name));
      }
      if (gm.pca[m].num_channels() !=
          static_cast<Eigen::Index>(model.modalities[m].channels.size())) {
        throw InvalidArgument(
            fmt::format("gesture {}: PCA of modality {} has {} channels, expected {}", gm.name,
                        model.modalities[m].name, gm.pca[m].num_channels(),
                        model.modalities[m].channels.size()));
      }
    }
    models::Validate(gm.hmm);
    const auto* e = std::get_if<models::GaussianDiagEmissionParameters>(&gm.hmm.emission);
    const Eigen::Index dims = DimensionOffset(gm, nm);
    if (e == nullptr || e->means.cols() != dims) {
      throw InvalidArgument(fmt::format(
          "gesture {}: expected a gaussian-diag HMM over {} dimensions (the modalities' PCA "
          "components), found {}",
          gm.name, dims,
          e == nullptr ? models::EmissionTypeName(gm.hmm.emission)
                       : fmt::format("{} dimensions", e->means.cols())));
    }
    if (gm.mean_scores.rows() != model.frames || gm.mean_scores.cols() != dims ||
        !gm.mean_scores.allFinite()) {
      throw InvalidArgument(
          fmt::format("gesture {}: expected finite mean_scores of {} x {}, found {} x {}", gm.name,
                      model.frames, dims, gm.mean_scores.rows(), gm.mean_scores.cols()));
    }
    Eigen::Index channels = 0;
    for (const Modality& mod : model.modalities) {
      channels += static_cast<Eigen::Index>(mod.channels.size());
    }
    if (gm.start.size() != channels || !gm.start.allFinite()) {
      throw InvalidArgument(
          fmt::format("gesture {}: expected a finite start of {} values (every modality's "
                      "channels), found {}",
                      gm.name, channels, gm.start.size()));
    }
    const Eigen::Index states = gm.hmm.num_states();
    if (gm.time_means.size() != states || gm.time_variances.size() != states ||
        !gm.time_means.allFinite() || !gm.time_variances.allFinite() ||
        !(gm.time_variances.array() > 0).all()) {
      throw InvalidArgument(fmt::format(
          "gesture {}: expected time_means and time_variances of {} values (one per state), "
          "finite, the variances > 0, found {} and {}",
          gm.name, states, gm.time_means.size(), gm.time_variances.size()));
    }
    if (gm.thresholds.size() != AllOf(nm)) {
      throw InvalidArgument(
          fmt::format("gesture {}: expected {} thresholds (one per subset of "
                      "modalities), found {}",
                      gm.name, AllOf(nm), gm.thresholds.size()));
    }
    for (size_t k = 0; k < gm.thresholds.size(); ++k) {
      const Threshold& t = gm.thresholds[k];
      if (t.subset != k + 1 || !std::isfinite(t.log_likelihood) || !(t.margin >= 0) ||
          !std::isfinite(t.margin)) {
        throw InvalidArgument(fmt::format(
            "gesture {}: threshold {} expected subset {} with a finite log-likelihood and a finite "
            "margin >= 0",
            gm.name, k, k + 1));
      }
    }
    if (gm.demonstrations < 1) {
      throw InvalidArgument(fmt::format("gesture {}: expected at least 1 demonstration", gm.name));
    }
  }
}

}  // namespace

std::optional<MemberProblem> FindProblem(const ImitationModel& model) {
  MemberProblem where{"", std::nullopt, ""};
  try {
    CheckModel(model, where);
  } catch (const InvalidArgument& error) {  // signal's and models' own Validate included
    where.message = error.what();
    return where;
  }
  return std::nullopt;
}

void Validate(const ImitationModel& model) {
  if (auto problem = FindProblem(model)) throw InvalidArgument(problem->message);
}

GaussianHmm MarginalHmm(const GestureModel& g, Subset subset) {
  const auto& e = std::get<models::GaussianDiagEmissionParameters>(g.hmm.emission);
  std::vector<Eigen::Index> cols;
  for (size_t m = 0; m < g.pca.size(); ++m) {
    if (!(subset & (1u << m))) continue;
    const Eigen::Index offset = DimensionOffset(g, m);
    for (Eigen::Index k = 0; k < g.pca[m].num_components(); ++k) cols.push_back(offset + k);
  }
  if (cols.empty()) throw InvalidArgument("expected a non-empty subset of modalities");
  Eigen::MatrixXd means = e.means(Eigen::all, cols);
  Eigen::MatrixXd variances = e.variances(Eigen::all, cols);
  return GaussianHmm(models::StateChain(g.hmm.initial, g.hmm.transitions, g.hmm.exit),
                     models::GaussianDiagEmission(std::move(means), std::move(variances)));
}

// --- pre-processing ----------------------------------------------------------------

Observation Prepare(const ImitationModel& model, const Demonstration& demo) {
  return Prepare(model, demo, FullSubset(model));
}

Observation Prepare(const ImitationModel& model, const Demonstration& demo, Subset subset) {
  Observation out;
  for (size_t at = 0; at < model.modalities.size(); ++at) {
    const Modality& m = model.modalities[at];
    if (!(subset & (1u << at))) {
      out.modalities.emplace_back();
      out.first.emplace_back();
      continue;
    }
    const TimeSeries* series = nullptr;
    for (const auto& [name, s] : demo.streams) {
      if (name == m.stream) series = &s;
    }
    if (series == nullptr) {
      throw InvalidArgument(
          fmt::format("demonstration {}: no stream {} (modality {})", demo.id, m.stream, m.name));
    }
    if (series->num_frames() < 2) {
      throw InvalidArgument(fmt::format(
          "demonstration {}: stream {} has {} frame(s), expected at least 2 for time normalisation",
          demo.id, m.stream, series->num_frames()));
    }
    std::vector<Eigen::Index> cols;
    for (const auto& c : m.channels) {
      const auto index = series->FindChannel(c);
      if (!index) {
        throw InvalidArgument(
            fmt::format("demonstration {}: stream {} has no channel {} (modality {})", demo.id,
                        m.stream, c, m.name));
      }
      cols.push_back(*index);
    }
    FrameMatrix raw = series->frames()(Eigen::all, cols);
    for (Eigen::Index t = 0; t < raw.rows(); ++t) {
      for (Eigen::Index c = 0; c < raw.cols(); ++c) {
        if (!std::isfinite(raw(t, c))) {
          throw InvalidArgument(fmt::format(
              "demonstration {}: stream {} frame {} channel {} is {}, expected a finite value "
              "(modality {}; PCA and the HMM need complete frames)",
              demo.id, m.stream, t, m.channels[static_cast<size_t>(c)], raw(t, c), m.name));
        }
      }
    }
    // Seed 002 section 3: "interpolation, normalization in time (same number
    // of data for each time series)" -- by time, so that irregular
    // timestamps are honoured; this is what synchronises modalities recorded
    // at different rates.
    FrameMatrix normalised;
    if (series->has_timestamps()) {
      std::vector<Channel> channels;
      for (const auto& c : m.channels) channels.push_back({c, ""});
      normalised =
          signal::NormalizeLength(
              TimeSeries::WithTimestamps(std::move(raw), std::move(channels), series->timestamps()),
              model.frames)
              .frames();
    } else {
      normalised = signal::NormalizeLength(raw, model.frames);
    }
    // "... and shifting such as the first data points coincide."
    const Eigen::RowVectorXd first = normalised.row(0);
    if (model.shift_start) normalised.rowwise() -= first;
    out.first.push_back(first);
    out.modalities.push_back(std::move(normalised));
  }
  return out;
}

FrameMatrix Scores(const ImitationModel& model, size_t g, const Observation& observation,
                   Subset subset) {
  const GestureModel& gm = model.gestures[g];
  Eigen::Index dims = 0;
  for (size_t m = 0; m < gm.pca.size(); ++m) {
    if (subset & (1u << m)) dims += gm.pca[m].num_components();
  }
  FrameMatrix out(model.frames, dims);
  Eigen::Index at = 0;
  for (size_t m = 0; m < gm.pca.size(); ++m) {
    if (!(subset & (1u << m))) continue;
    const Eigen::Index k = gm.pca[m].num_components();
    out.middleCols(at, k) = signal::Project(gm.pca[m], observation.modalities[m]);
    at += k;
  }
  return out;
}

// --- fitting ---------------------------------------------------------------------

double ResidualLogLikelihood(const signal::Pca& pca, const FrameMatrix& frames) {
  const Eigen::Index d = pca.num_channels(), k = pca.num_components();
  if (k >= d || !(pca.explained_variance_ratio(0) > 0)) return 0.0;
  const double total = pca.explained_variance(0) / pca.explained_variance_ratio(0);
  const double variance =
      std::max((total - pca.explained_variance.sum()) / static_cast<double>(d - k),
               kResidualVarianceFloor * total / static_cast<double>(d));
  const FrameMatrix centred = frames.rowwise() - pca.mean.transpose();
  const FrameMatrix residual = centred - (centred * pca.components.transpose()) * pca.components;
  const double frames_count = static_cast<double>(frames.rows());
  return -0.5 * frames_count * static_cast<double>(d - k) *
             std::log(2 * std::numbers::pi * variance) -
         0.5 * residual.squaredNorm() / variance;
}

double LogLikelihood(const ImitationModel& model, size_t g, const Observation& observation,
                     Subset subset) {
  const FrameMatrix x = Scores(model, g, observation, subset);
  double ll = MarginalHmm(model.gestures[g], subset).LogLikelihood(View(x));
  for (size_t m = 0; m < model.modalities.size(); ++m) {
    if (subset & (1u << m)) {
      ll += ResidualLogLikelihood(model.gestures[g].pca[m], observation.modalities[m]);
    }
  }
  return ll;
}

namespace {

// A gesture's PCA, HMM and mean trajectory from some of its observations.
struct GestureCore {
  GestureModel model;
  std::vector<train::SelectionRow> rows;
  size_t best = 0;
};

train::RestartOptions RestartOptionsFor(const FitOptions& o, double floor) {
  train::RestartOptions r;
  r.restarts = o.restarts;
  r.start.topology = o.topology;
  r.start.max_jump = o.max_jump;
  r.start.init.seed = o.seed;
  r.start.init.variance_floor = floor;
  r.training.emission.variance_floor = floor;
  return r;
}

models::HmmParameters ToParameters(const GaussianHmm& hmm) {
  models::HmmParameters p;
  p.initial = hmm.chain().initial();
  p.transitions = hmm.chain().transitions();
  p.exit = hmm.chain().exit();
  p.emission =
      models::GaussianDiagEmissionParameters{hmm.emission().means(), hmm.emission().variances()};
  return p;
}

// `states` > 0: that many states (leave-one-out); 0: BIC over the range.
GestureCore FitCore(const ImitationModel& shape, const std::string& name,
                    std::span<const Observation* const> obs, const FitOptions& o,
                    Eigen::Index states) {
  GestureCore out;
  GestureModel& g = out.model;
  g.name = name;
  g.demonstrations = static_cast<int>(obs.size());
  const size_t nm = shape.modalities.size();
  // Seed 002 section 3.1: PCA applied separately to each modality.
  double floor = std::numeric_limits<double>::infinity();
  for (size_t m = 0; m < nm; ++m) {
    signal::PcaFitter fitter(static_cast<Eigen::Index>(shape.modalities[m].channels.size()));
    for (const Observation* x : obs) fitter.Add(x->modalities[m]);
    g.pca.push_back(fitter.Finish({.variance_fraction = o.pca_variance}));
    // The floor follows the modality's scale: PCA scores carry its unit.
    const signal::Pca& p = g.pca.back();
    const double mean_variance =
        p.explained_variance.sum() / static_cast<double>(p.num_components());
    if (mean_variance > 0) floor = std::min(floor, o.relative_variance_floor * mean_variance);
  }
  if (!std::isfinite(floor)) floor = o.relative_variance_floor;  // every modality constant
  ImitationModel one = shape;
  one.gestures = {g};
  std::vector<FrameMatrix> scores;
  for (const Observation* x : obs) scores.push_back(Scores(one, 0, *x, FullSubset(shape)));
  std::vector<ConstFramesView> views;
  for (const auto& s : scores) views.push_back(View(s));
  const train::RestartOptions restart = RestartOptionsFor(o, floor);
  if (states > 0) {
    auto r = train::FitWithRestarts<models::GaussianDiagEmission>(views, states, restart);
    g.hmm = ToParameters(r.best.model);
  } else {
    train::SelectionOptions select{.fit = restart, .criterion = train::Criterion::kBic};
    auto r = train::SelectStates<models::GaussianDiagEmission>(views, o.min_states, o.max_states,
                                                               select);
    g.hmm = ToParameters(r.models[r.best]);
    out.rows = std::move(r.rows);
    out.best = r.best;
  }
  g.mean_scores = Eigen::MatrixXd::Zero(shape.frames, scores.front().cols());
  for (const auto& s : scores) g.mean_scores += s;
  g.mean_scores /= static_cast<double>(scores.size());
  // Where an unobserved modality starts (reproduce.h), and when each state
  // is visited, for GMR over time (seed 004 section III-C).
  Eigen::Index channels = 0;
  for (const Modality& mod : shape.modalities)
    channels += static_cast<Eigen::Index>(mod.channels.size());
  g.start = Eigen::VectorXd::Zero(channels);
  for (const Observation* x : obs) {
    Eigen::Index at = 0;
    for (size_t m = 0; m < nm; ++m) {
      g.start.segment(at, x->first[m].size()) += x->first[m].transpose();
      at += x->first[m].size();
    }
  }
  g.start /= static_cast<double>(obs.size());
  const generate::TimeStatistics ts =
      generate::EstimateTimeStatistics(MarginalHmm(g, FullSubset(shape)), views);
  g.time_means = ts.means;
  g.time_variances = ts.variances;
  return out;
}

}  // namespace

FitResult Fit(const Dataset& dataset, std::span<const ModalitySpec> specs, const FitOptions& o) {
  Validate(o);
  FitResult result;
  ImitationModel& model = result.model;
  model.label_key = o.label_key;
  model.frames = o.frames;
  model.shift_start = o.shift_start;
  model.rule = o.rule;
  model.reject_quantile = o.reject_quantile;
  model.modalities = ResolveModalities(dataset.streams(), specs);
  const size_t nm = model.modalities.size();
  Validate(o, model.modalities);
  // Gestures by label, sorted by name.
  std::map<std::string, std::vector<size_t>> by_label;
  for (size_t i = 0; i < dataset.size(); ++i) {
    const std::string* label = dataset[i].FindMetadata(o.label_key);
    if (label == nullptr || label->empty()) {
      throw InvalidArgument(fmt::format(
          "demonstration {} has no metadata '{}', expected every training demonstration to name "
          "its gesture there (--label-key)",
          dataset[i].id, o.label_key));
    }
    by_label[*label].push_back(i);
  }
  if (by_label.empty()) throw InvalidArgument("the dataset has no demonstration to fit");
  std::vector<Observation> obs;
  for (size_t i = 0; i < dataset.size(); ++i) obs.push_back(Prepare(model, dataset[i]));

  // Fig. 7's bounds: sigma_max from the data unless given (the seed measures
  // it on one minute of random arm motion, which a dataset does not hold: the
  // spread of the modality over every training frame stands for it).
  for (size_t m = 0; m < nm; ++m) {
    Modality& mod = model.modalities[m];
    if (const ModalityValue* v = FindValue(o.sigma_max, mod.name)) {
      mod.sigma_max = v->value;
    } else {
      double largest = 0;
      for (Eigen::Index c = 0; c < obs.front().modalities[m].cols(); ++c) {
        // Two passes (mean, then squares about it): no cancellation when a
        // channel sits far from 0 (--no-shift).
        double sum = 0, n = 0, squares = 0;
        for (const auto& x : obs) {
          sum += x.modalities[m].col(c).sum();
          n += static_cast<double>(x.modalities[m].rows());
        }
        const double mean = sum / n;
        for (const auto& x : obs) {
          squares += (x.modalities[m].col(c).array() - mean).square().sum();
        }
        largest = std::max(largest, std::sqrt(squares / n));
      }
      mod.sigma_max = largest;
    }
    const ModalityValue* lo = FindValue(o.sigma_min, mod.name);
    mod.sigma_min = lo != nullptr ? lo->value : 0.05 * mod.sigma_max;
    if (!(mod.sigma_min < mod.sigma_max)) {
      throw InvalidArgument(fmt::format(
          "modality {}: sigma_min {} is not below sigma_max {} (a constant modality, or "
          "--sigma-min/--sigma-max out of order)",
          mod.name, mod.sigma_min, mod.sigma_max));
    }
  }

  std::vector<std::string> names;
  std::vector<std::vector<const Observation*>> members;
  for (const auto& [label, indices] : by_label) {
    names.push_back(label);
    members.emplace_back();
    for (size_t i : indices) members.back().push_back(&obs[i]);
  }
  const size_t ng = names.size();
  std::vector<GestureCore> cores(ng);
  ParallelFor(
      static_cast<int64_t>(ng), o.threads,
      [&](int64_t g) {
        cores[static_cast<size_t>(g)] =
            FitCore(model, names[static_cast<size_t>(g)], members[static_cast<size_t>(g)], o, 0);
      },
      [&](int64_t done) { ProgressTo(o.reporter, "imitate fit", done, static_cast<int64_t>(ng)); });
  for (auto& c : cores) {
    model.gestures.push_back(c.model);
    result.gestures.push_back({c.model.name, std::move(c.rows), c.best});
  }

  // Thresholds (docs/imitation.md section 5): every training demonstration's
  // per-frame log-likelihood under its own gesture's model fitted without it
  // (leave-one-out, with the state count BIC chose), and its margin over the
  // best other model, for every subset of the modalities.
  const Subset subsets = AllOf(nm);
  // own[g][i][s - 1]: demonstration i of gesture g under its leave-one-out model.
  std::vector<std::vector<std::vector<double>>> own(ng);
  ImitationModel shape = model;
  shape.gestures.clear();
  ParallelFor(
      static_cast<int64_t>(ng), o.threads,
      [&](int64_t gi) {
        const size_t g = static_cast<size_t>(gi);
        const auto& list = members[g];
        own[g].assign(list.size(), std::vector<double>(subsets));
        for (size_t i = 0; i < list.size(); ++i) {
          ImitationModel loo = shape;
          if (list.size() >= 2) {
            std::vector<const Observation*> rest;
            for (size_t k = 0; k < list.size(); ++k) {
              if (k != i) rest.push_back(list[k]);
            }
            loo.gestures = {
                FitCore(model, names[g], rest, o, model.gestures[g].hmm.num_states()).model};
          } else {
            loo.gestures = {model.gestures[g]};  // one demonstration: nothing to leave out
          }
          for (Subset s = 1; s <= subsets; ++s) {
            own[g][i][s - 1] =
                LogLikelihood(loo, 0, *list[i], s) / static_cast<double>(model.frames);
          }
        }
      },
      [](int64_t) {});
  for (size_t g = 0; g < ng; ++g) {
    GestureModel& gm = model.gestures[g];
    for (Subset s = 1; s <= subsets; ++s) {
      std::vector<double> ll, margins;
      for (size_t i = 0; i < members[g].size(); ++i) {
        const double mine = own[g][i][s - 1];
        double other = -std::numeric_limits<double>::infinity();
        for (size_t h = 0; h < ng; ++h) {
          if (h == g) continue;
          other = std::max(other, LogLikelihood(model, h, *members[g][i], s) /
                                      static_cast<double>(model.frames));
        }
        ll.push_back(mine);
        margins.push_back(mine - other);
      }
      std::sort(ll.begin(), ll.end());
      std::sort(margins.begin(), margins.end());
      const double q = o.reject_quantile;
      Threshold t{.subset = s, .log_likelihood = Quantile(ll, q)};
      // "Far enough from the others": the margin must exceed how much the
      // model's own log-likelihood varies over its demonstrations (the
      // spread between the q and 1 - q quantiles), but never more than the
      // margin the training demonstrations themselves reach (quantile q),
      // or confusable gestures would reject their own. With one gesture
      // there is no other model: no margin to demand.
      t.margin = ng == 1 ? 0.0
                         : std::max(0.0, std::min(Quantile(ll, 1 - q) - Quantile(ll, q),
                                                  Quantile(margins, q)));
      if (!std::isfinite(t.log_likelihood) || !std::isfinite(t.margin)) {
        throw InvalidArgument(
            fmt::format("gesture {}: the leave-one-out log-likelihoods of subset {} are not finite",
                        gm.name, SubsetName(model, s)));
      }
      gm.thresholds.push_back(t);
    }
  }
  Validate(model);
  return result;
}

// --- recognition -----------------------------------------------------------------

Recognition Recognize(const ImitationModel& model, const Observation& observation, Subset subset) {
  if (subset == 0 || subset > FullSubset(model)) {
    throw InvalidArgument(fmt::format("subset {}: expected a non-empty subset of the {} modalities",
                                      subset, model.modalities.size()));
  }
  Recognition r;
  r.subset = subset;
  const size_t ng = model.gestures.size();
  for (size_t g = 0; g < ng; ++g) {
    const double ll = LogLikelihood(model, g, observation, subset);
    r.log_likelihoods.push_back(ll);
    r.per_frame.push_back(ll / static_cast<double>(model.frames));
  }
  r.best = static_cast<size_t>(std::max_element(r.per_frame.begin(), r.per_frame.end()) -
                               r.per_frame.begin());
  double second = -std::numeric_limits<double>::infinity();
  for (size_t g = 0; g < ng; ++g) {
    if (g != r.best) second = std::max(second, r.per_frame[g]);
  }
  r.margin = r.per_frame[r.best] - second;
  const Threshold& t = model.gestures[r.best].thresholds[subset - 1];
  r.score = r.per_frame[r.best] - t.log_likelihood;
  if (model.rule == RejectionRule::kMargin) r.score = std::min(r.score, r.margin - t.margin);
  if (std::isnan(r.score)) r.score = -std::numeric_limits<double>::infinity();
  r.accepted = r.score >= 0;
  return r;
}

Recognition Recognize(const ImitationModel& model, const Demonstration& demo, Subset subset) {
  return Recognize(model, Prepare(model, demo), subset);
}

// --- the cost J ------------------------------------------------------------------

double Weight(double sigma, double lo, double hi) {
  if (sigma <= lo) return 1.0;
  if (sigma >= hi) return 0.0;
  return 0.5 * (1.0 + std::cos(std::numbers::pi * (sigma - lo) / (hi - lo)));
}

Cost ComputeCost(const ImitationModel& model, const Observation& observation, size_t g,
                 Subset subset) {
  if (g >= model.gestures.size()) {
    throw InvalidArgument(
        fmt::format("gesture {}: expected an index below {}", g, model.gestures.size()));
  }
  const GestureModel& gm = model.gestures[g];
  const GaussianHmm hmm = MarginalHmm(gm, subset);
  const FrameMatrix x = Scores(model, g, observation, subset);
  const models::ViterbiPath path = hmm.Decode(View(x));
  Cost c;
  c.gesture = g;
  c.subset = subset;
  const Eigen::Index T = x.rows();
  Eigen::Index col = 0;
  double total = 0, total_rescaled = 0;
  for (size_t m = 0; m < gm.pca.size(); ++m) {
    if (!(subset & (1u << m))) continue;
    const Modality& mod = model.modalities[m];
    const Eigen::Index k_m = gm.pca[m].num_components();
    const Eigen::Index full = DimensionOffset(gm, m);
    double modality_sum = 0;
    for (Eigen::Index k = 0; k < k_m; ++k, ++col) {
      double e = 0, e_rescaled = 0, sigma = 0;
      for (Eigen::Index t = 0; t < T; ++t) {
        const auto q = static_cast<Eigen::Index>(path.states[static_cast<size_t>(t)]);
        e += std::abs(x(t, col) - hmm.emission().means()(q, col));        // eq. 3
        e_rescaled += std::abs(x(t, col) - gm.mean_scores(t, full + k));  // eq. 4
        sigma += std::sqrt(hmm.emission().variances()(q, col));           // eq. 6
      }
      e /= static_cast<double>(T);
      e_rescaled /= static_cast<double>(T);
      sigma /= static_cast<double>(T);
      const double w = Weight(sigma, mod.sigma_min, mod.sigma_max);
      const double j = 1.0 - Weight(e, mod.sigma_min, mod.sigma_max);  // eq. 2
      const double j_rescaled = 1.0 - Weight(e_rescaled, mod.sigma_min, mod.sigma_max);
      c.modality.push_back(m);
      c.e.push_back(e);
      c.j.push_back(j);
      c.e_rescaled.push_back(e_rescaled);
      c.j_rescaled.push_back(j_rescaled);
      c.w.push_back(w);
      modality_sum += w * j;
      total += w * j;
      total_rescaled += w * j_rescaled;
    }
    c.modality_j_tot.push_back(modality_sum / static_cast<double>(k_m));  // eq. 5 per modality
  }
  c.j_tot = total / static_cast<double>(col);  // eq. 5
  c.j_tot_rescaled = total_rescaled / static_cast<double>(col);
  return c;
}

Cost ComputeCost(const ImitationModel& model, const Demonstration& demo, size_t g, Subset subset) {
  return ComputeCost(model, Prepare(model, demo), g, subset);
}

}  // namespace apprentice::imitation
