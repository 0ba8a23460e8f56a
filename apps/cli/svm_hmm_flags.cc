// SPDX-License-Identifier: Apache-2.0
// The seed-001 recogniser's command-line options (svm_hmm_flags.h).
#include "svm_hmm_flags.h"

#include <exception>

#include <fmt/format.h>

#include "apprentice/core/error.h"
#include "apprentice/recognition/evaluation.h"

namespace apprentice::cli {

namespace {

std::string Prefix(const char* methods, bool for_eval) { return for_eval ? methods : ""; }

}  // namespace

std::vector<int> ParseOffsets(const std::string& text) {
  std::vector<int> out;
  if (text.empty()) return out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    size_t used = 0;
    int k = 0;
    try {
      k = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    // Bounded so that the stacked frame (2 x offsets x channels wide) stays small.
    if (used != item.size() || item.empty() || k < 1 || k > 100000 || out.size() >= 64) {
      throw InvalidArgument(fmt::format(
          "--context {}: expected at most 64 comma-separated frame offsets in [1, 100000] (e.g. "
          "5,10), found {}",
          text, QuoteFound(item)));
    }
    out.push_back(k);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// `option`'s comma-separated `what`s (empty text = none; an empty item is refused).
std::vector<std::string> SplitList(const std::string& option, const std::string& what,
                                   const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (!text.empty() && start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) {
      throw InvalidArgument(fmt::format("{} {}: expected comma-separated {}, found an empty one",
                                        option, QuoteFound(text), what));
    }
    out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

void AddSvmHmmFlags(CLI::App* cmd, SvmHmmFlags& flags, bool for_eval) {
  cmd->add_option("--subsample", flags.subsample, "Every N-th labelled frame trains the SVM")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--features", flags.features,
                  "Feature set: seed001, slave, slave+master, all (+dpos: position differences)")
      ->capture_default_str();
  cmd->add_option("--scaling", flags.scaling, "min-max, z-score or none")
      ->check(CLI::IsMember({"min-max", "z-score", "none"}))
      ->capture_default_str();
  cmd->add_option("--sigma", flags.sigma, "Gaussian filter sigma in frames (0 = off)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--context", flags.context,
                  "Temporal context: frame offsets K,… (frames t±K appended; at most 64 offsets "
                  "in [1, 100000])");
  cmd->add_option("--trial-normalization", flags.trial_normalization,
                  "Per-trial normalisation after the scaling: none, center (subtract the trial's "
                  "own mean) or z-score (and divide by its own std)")
      ->check(CLI::IsMember({"none", "center", "z-score"}))
      ->capture_default_str();
  cmd->add_option("--trial-normalization-channels", flags.trial_normalization_channels,
                  "Channel patterns P,… the trial normalisation applies to (default: all), "
                  "e.g. '*_pos_?'");
  cmd->add_option("--emission", flags.emission,
                  Prefix("svm-hmm: ", for_eval) + "confusion or scaled");
  cmd->add_option("--duration", flags.duration,
                  Prefix("svm-hmm: ", for_eval) + "geometric, left-right[:N] or fitted");
  cmd->add_option(
         "--emission-weight", flags.emission_weight,
         Prefix("svm-hmm, hhmm-svm: ", for_eval) +
             (for_eval ? "exponent on the emissions (default: chosen per fold)"
                       : "exponent on the emissions (default: chosen by inner cross-validation)"))
      ->check(CLI::Range(1e-9, 1e9));
  cmd->add_option("--decode", flags.decode,
                  Prefix("svm-hmm: ", for_eval) +
                      "viterbi (best path) or posterior (per-frame posterior marginals)");
  cmd->add_option("--transition-pseudo-count", flags.transition_pseudo_count,
                  Prefix("svm-hmm: ", for_eval) + "pseudo-count added to every action transition")
      ->check(CLI::Range(0.0, 1e9));
}

recognition::FeatureOptions FeatureOptionsOf(const SvmHmmFlags& flags) {
  recognition::FeatureOptions f;
  f.set = flags.features;
  f.scaling = flags.scaling;
  f.gaussian_sigma = flags.sigma;
  f.context_offsets = ParseOffsets(flags.context);
  f.trial_normalisation = flags.trial_normalization;
  f.trial_normalisation_channels = SplitList("--trial-normalization-channels", "channel patterns",
                                             flags.trial_normalization_channels);
  return f;
}

bool HasDecoderVariant(const SvmHmmFlags& flags, bool with_weight) {
  return !flags.emission.empty() || !flags.duration.empty() || !flags.decode.empty() ||
         (flags.emission_weight && with_weight) || flags.transition_pseudo_count;
}

recognition::ClassifierHmmOptions DecoderVariantOf(const SvmHmmFlags& flags) {
  recognition::ClassifierHmmOptions h = recognition::DefaultClassifierHmmOptions();
  if (!flags.emission.empty()) h.emission = recognition::ParseEmissionKind(flags.emission);
  if (!flags.duration.empty()) h.duration = recognition::ParseDuration(flags.duration);
  if (!flags.decode.empty()) h.decode = recognition::ParseDecodeRule(flags.decode);
  if (flags.emission_weight) {
    if (!(*flags.emission_weight > 0)) {
      throw InvalidArgument(
          fmt::format("--emission-weight: expected > 0, found {}", *flags.emission_weight));
    }
    h.emission_weight = *flags.emission_weight;
  }
  if (flags.transition_pseudo_count) {
    if (!(*flags.transition_pseudo_count >= 0)) {
      throw InvalidArgument(fmt::format("--transition-pseudo-count: expected >= 0, found {}",
                                        *flags.transition_pseudo_count));
    }
    h.transition_pseudo_count = *flags.transition_pseudo_count;
  }
  return h;
}

}  // namespace apprentice::cli
