// SPDX-License-Identifier: Apache-2.0
#pragma once
// The dynamic-range case of the recursions' tests (hmm_test.cc, hhmm_test.cc).

#include "apprentice/models/hmm.h"

namespace apprentice::models {

// Log-likelihoods of two states (or branches) that never switch: state 0 fits
// the first 3 frames 247 nats better per frame, state 1 the next 10 frames 600
// nats better, so the path is state 1 throughout while a scaled forward pass
// carries it at e^-741 (a denormal) behind state 0 after frame 2.
inline LogLikelihoodMatrix TwoBranches() {
  LogLikelihoodMatrix l(13, 2);
  for (Eigen::Index t = 0; t < l.rows(); ++t) {
    if (t < 3) {
      l.row(t) << 0.0, -247.0;
    } else {
      l.row(t) << -600.0, 0.0;
    }
  }
  return l;
}

}  // namespace apprentice::models
