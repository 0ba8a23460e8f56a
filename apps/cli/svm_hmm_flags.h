// SPDX-License-Identifier: Apache-2.0
#pragma once

// The seed-001 recogniser's command-line options, shared by `eval` (its
// svm-hmm method) and `recognize fit`, so both parse them alike.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apprentice/recognition/features.h"
#include "apprentice/recognition/segmentation_methods.h"

namespace apprentice::cli {

struct SvmHmmFlags {
  std::string features = "seed001", scaling = "min-max", context;
  std::string trial_normalization = "none", trial_normalization_channels;
  std::string emission, duration, decode;
  std::optional<double> emission_weight, transition_pseudo_count;
  double sigma = 2.0;
  int subsample = 6;
};

/// Registers --subsample, --features, --scaling, --sigma, --context,
/// --trial-normalization(-channels), --emission, --duration, --emission-weight,
/// --decode and --transition-pseudo-count, in that order. `for_eval` prefixes
/// the decoder options' help with the methods that read them.
void AddSvmHmmFlags(CLI::App* cmd, SvmHmmFlags& flags, bool for_eval);

/// The feature options the flags give.
/// @throws InvalidArgument for a malformed --context or channel list.
recognition::FeatureOptions FeatureOptionsOf(const SvmHmmFlags& flags);

/// Whether any decoder flag is given (`with_weight`: --emission-weight counts).
bool HasDecoderVariant(const SvmHmmFlags& flags, bool with_weight);

/// DefaultClassifierHmmOptions with the given decoder flags applied.
/// @throws InvalidArgument for a bad value.
recognition::ClassifierHmmOptions DecoderVariantOf(const SvmHmmFlags& flags);

/// Parses --context's "K,K,...": at most 64 frame offsets in [1, 100000].
std::vector<int> ParseOffsets(const std::string& text);

/// `option`'s comma-separated `what`s (empty text = none; an empty item is refused).
std::vector<std::string> SplitList(const std::string& option, const std::string& what,
                                   const std::string& text);

}  // namespace apprentice::cli
