// SPDX-License-Identifier: Apache-2.0
// Built against an installed apprentice *without* -march=native, so it checks
// that Eigen objects cross the library boundary safely.
#include <cstdio>

#include "apprentice/io/dataset_io.h"
#include "apprentice/version.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  apprentice::Dataset d = apprentice::io::LoadDataset(argv[1]);
  const auto folds = apprentice::MakeFolds(d, "louo");
  apprentice::FrameMatrix copy =
      d[0].primary_stream().frames();  // Allocated here, from library data.
  std::printf("apprentice %s: %zu demonstrations, %zu louo folds, %td frames\n", APPRENTICE_VERSION,
              d.size(), folds.size(), copy.rows());
  return d.size() == 6 && folds.size() == 3 ? 0 : 1;
}
