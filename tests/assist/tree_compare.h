// SPDX-License-Identifier: Apache-2.0
#pragma once

// Shared by the assist tests: two primitive trees equal node for node,
// parameter for parameter (incremental against batch runs).

#include <gtest/gtest.h>

#include "apprentice/assist/primitive_tree.h"

namespace apprentice::assist {

inline void ExpectSameTree(const PrimitiveTree& a, const PrimitiveTree& b) {
  ASSERT_EQ(a.nodes().size(), b.nodes().size());
  EXPECT_EQ(a.root_members(), b.root_members());
  for (size_t i = 0; i < a.nodes().size(); ++i) {
    const TreeNode &x = a.nodes()[i], &y = b.nodes()[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.children, y.children);
    EXPECT_EQ(x.members, y.members);
    EXPECT_EQ(x.label, y.label);
    EXPECT_EQ(x.merged, y.merged);
    EXPECT_EQ(x.model.hmm.chain().initial(), y.model.hmm.chain().initial());
    EXPECT_EQ(x.model.hmm.chain().transitions(), y.model.hmm.chain().transitions());
    EXPECT_EQ(x.model.hmm.emission().means(), y.model.hmm.emission().means());
    EXPECT_EQ(x.model.hmm.emission().variances(), y.model.hmm.emission().variances());
    EXPECT_EQ(x.model.duration, y.model.duration);
    EXPECT_EQ(x.model.generalized, y.model.generalized);
  }
  EXPECT_EQ(a.graph().counts(), b.graph().counts());
}

}  // namespace apprentice::assist
