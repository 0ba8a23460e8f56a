// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/signal_file.h"

#include <string>

#include <fmt/format.h>

#include "apprentice/io/archive.h"

namespace apprentice::io {

Json PcaToJson(const signal::Pca& pca) {
  signal::Validate(pca);
  Json j = Json::object();
  j["mean"] = VectorToJson(pca.mean, "PCA mean");
  j["components"] = MatrixToJson(pca.components, "PCA components");
  j["explained_variance"] = VectorToJson(pca.explained_variance, "PCA explained variance");
  j["explained_variance_ratio"] =
      VectorToJson(pca.explained_variance_ratio, "PCA explained variance ratio");
  j["whiten"] = pca.whiten;
  return j;
}

signal::Pca PcaFromJson(const JsonValue& json) {
  json.CheckKeys(
      {"mean", "components", "explained_variance", "explained_variance_ratio", "whiten"});
  signal::Pca pca;
  pca.mean = json.At("mean").Vector();
  const Eigen::Index d = pca.mean.size();
  if (d < 1) json.At("mean").Fail("expected at least 1 channel, found an empty array");
  const JsonValue components = json.At("components");
  const auto k = static_cast<Eigen::Index>(components.ArraySize());
  if (k < 1 || k > d) {
    components.Fail(fmt::format("expected 1 to {} components (rows), found {}", d, k));
  }
  pca.components = components.Matrix(k, d);
  pca.explained_variance = json.At("explained_variance").Vector(k);
  pca.explained_variance_ratio = json.At("explained_variance_ratio").Vector(k);
  pca.whiten = json.At("whiten").Bool();
  // The checks of signal::Validate, each placed at its member (and row).
  if (std::optional<signal::PcaProblem> problem = signal::FindProblem(pca)) {
    const JsonValue member = json.At(problem->member);
    if (problem->index) member.At(static_cast<size_t>(*problem->index)).Fail(problem->message);
    member.Fail(problem->message);
  }
  return pca;
}

Json ScalingToJson(const signal::Scaling& scaling) {
  signal::Validate(scaling);
  return WriteDescribed(scaling);
}

signal::Scaling ScalingFromJson(const JsonValue& json) {
  return ReadDescribed<signal::Scaling>(json);
}

}  // namespace apprentice::io
