// SPDX-License-Identifier: Apache-2.0
#include "apprentice/io/svm_file.h"

#include <cstdint>
#include <utility>

#include <fmt/format.h>

#include "apprentice/core/error.h"

namespace apprentice::io {

using classify::NumPairs;

Json SvmToJson(const classify::Svm& svm) {
  if (svm.dimension() == 0)
    throw InvalidArgument("SvmToJson: expected a trained model, found an empty one");
  const classify::SvmModel& s = svm.model();
  Json j = Json::object();
  j["num_classes"] = s.num_classes;
  j["dimension"] = s.dimension;
  j["c"] = FiniteNumber(s.parameters.c, "SVM C");
  j["gamma"] = FiniteNumber(s.parameters.gamma, "SVM gamma");
  j["trained_classes"] = s.trained_classes;
  j["class_sv_counts"] = s.class_sv_counts;
  j["support_vectors"] = MatrixToJson(s.support_vectors, "SVM support vectors");
  j["coefficients"] = MatrixToJson(s.coefficients, "SVM coefficients");
  j["rho"] = VectorToJson(s.rho, "SVM rho");
  if (s.probabilities) {
    j["prob_a"] = VectorToJson(s.prob_a, "SVM Platt A");
    j["prob_b"] = VectorToJson(s.prob_b, "SVM Platt B");
  }
  return j;
}

classify::Svm SvmFromJson(const JsonValue& json) {
  json.CheckKeys({"num_classes", "dimension", "c", "gamma", "trained_classes", "class_sv_counts",
                  "support_vectors", "coefficients", "rho", "prob_a", "prob_b", "format", "version",
                  "kind", "provenance"});
  classify::SvmModel s;
  s.num_classes = static_cast<int32_t>(json.At("num_classes").Int(1, INT32_MAX));
  s.dimension = json.At("dimension").Int(1, INT32_MAX);
  s.parameters = {.c = json.At("c").Positive(), .gamma = json.At("gamma").Positive()};
  const JsonValue classes = json.At("trained_classes");
  const size_t k = classes.ArraySize();
  if (k == 0) classes.Fail("expected at least one trained class, found none");
  for (size_t i = 0; i < k; ++i) {
    const auto c = static_cast<int32_t>(classes.At(i).Int(0, s.num_classes - 1));
    if (i > 0 && c <= s.trained_classes.back()) {
      classes.At(i).Fail(fmt::format("expected increasing class ids, found {} after {}", c,
                                     s.trained_classes.back()));
    }
    s.trained_classes.push_back(c);
  }
  const JsonValue counts = json.At("class_sv_counts");
  counts.ArraySize(k);
  int64_t l = 0;
  for (size_t i = 0; i < k; ++i) {
    s.class_sv_counts.push_back(counts.At(i).Int(k == 1 ? 0 : 1, INT32_MAX));
    l += s.class_sv_counts.back();
  }
  const JsonValue svs = json.At("support_vectors");
  svs.ArraySize(static_cast<size_t>(l));
  s.support_vectors = svs.Matrix(l, s.dimension);
  const auto kk = static_cast<Eigen::Index>(k);
  s.coefficients = json.At("coefficients").Matrix(k == 1 ? 0 : kk - 1, k == 1 ? 0 : l);
  s.rho = json.At("rho").Vector(NumPairs(kk));
  const auto a = json.Find("prob_a"), b = json.Find("prob_b");
  if (a.has_value() != b.has_value()) {
    json.Fail("expected both prob_a and prob_b or neither, found only one");
  }
  if (a) {
    s.prob_a = a->Vector(NumPairs(kk));
    s.prob_b = b->Vector(NumPairs(kk));
    s.probabilities = true;
  }
  // Everything above is located; FromModel's own checks are the backstop.
  try {
    return classify::Svm::FromModel(std::move(s));
  } catch (const InvalidArgument& error) {
    json.Fail(error.what());
  }
}

}  // namespace apprentice::io
