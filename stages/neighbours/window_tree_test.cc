#include "stages/neighbours/window_tree.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "stages/neighbours/neighbours.h"

namespace demoplan {
namespace {

// Sessions of a smooth motion with a little noise; session 2 repeats
// session 0 exactly, so that many distances tie.
struct World {
  Eigen::MatrixXd x;
  std::vector<int> offsets{0};
};

World Sessions(unsigned seed, int channels) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.01);
  std::uniform_real_distribution<double> vary(-0.3, 0.3);
  const std::vector<int> lengths{40, 33, 40, 27, 12, 2};
  World w;
  w.x.resize(std::accumulate(lengths.begin(), lengths.end(), 0), channels);
  int row = 0;
  for (std::size_t s = 0; s < lengths.size(); ++s) {
    const double phase = vary(rng), speed = 1 + vary(rng);
    for (int i = 0; i < lengths[s]; ++i, ++row) {
      for (int c = 0; c < channels; ++c) {
        w.x(row, c) = s == 2 ? w.x(i, c) : std::sin(0.1 * i * speed + c + phase) + noise(rng);
      }
    }
    w.offsets.push_back(row);
  }
  return w;
}

TEST(WindowTree, DistanceIsTheWindowedDistanceBitForBit) {
  const World w = Sessions(1, 7);
  for (int window : {1, 3, 5, 20}) {
    const WindowedRows rows(w.x, w.offsets, window);
    for (int i = 0; i < rows.size(); i += 3) {
      for (int j = 0; j < rows.size(); ++j) {
        ASSERT_EQ(rows.Distance(i, j), WindowedDistance(w.x, w.offsets, i, j, window))
            << i << " " << j << " w " << window;
      }
    }
  }
}

TEST(WindowTree, StreamGivesEveryRowInIncreasingDistanceLowerRowsFirstOnTies) {
  for (int window : {1, 2, 5, 9, 40}) {
    for (int channels : {1, 3, 7}) {
      const World w = Sessions(window * 10 + channels, channels);
      const WindowedRows rows(w.x, w.offsets, window);
      const WindowTree tree(rows);
      WindowTree::Scratch scratch;
      for (int i = 0; i < rows.size(); i += 7) {
        const int lo = std::max(rows.session_start(i), i - 4), hi = i + 2;
        std::vector<std::pair<double, int>> want;
        for (int j = 0; j < rows.size(); ++j) {
          if (j != i && (j < lo || j > hi)) want.push_back({WindowedDistance(w.x, w.offsets, i, j, window), j});
        }
        std::sort(want.begin(), want.end());
        std::vector<std::pair<double, int>> got;
        WindowTree::Stream stream(tree, scratch, i, lo, hi);
        int j = 0;
        double d = 0;
        while (stream.Next(&j, &d)) got.push_back({d, j});
        ASSERT_EQ(got, want) << "query " << i << ", w " << window << ", " << channels << " channels";
      }
    }
  }
}

TEST(WindowTree, WithinListsExactlyTheRowsInsideTheRadius) {
  const World w = Sessions(3, 4);
  const WindowedRows rows(w.x, w.offsets, 5);
  const WindowTree tree(rows);
  WindowTree::Scratch scratch;
  const int root = tree.short_windows_root();
  ASSERT_GE(root, 0);
  for (int i = 0; i < rows.size(); i += 5) {
    for (double tau : {0.0, 0.05, 0.3, 2.0}) {
      std::vector<std::pair<double, int>> got;
      tree.Within(i, tau, i, i, root, scratch, got);
      std::sort(got.begin(), got.end());
      std::vector<std::pair<double, int>> want;
      for (int j = 0; j < rows.size(); ++j) {
        if (j == i || rows.WindowOf(j) == rows.window()) continue;  // the subtree of cut windows
        const double d = rows.Distance(i, j);
        if (d <= tau) want.push_back({d, j});
      }
      std::sort(want.begin(), want.end());
      ASSERT_EQ(got, want) << "query " << i << ", tau " << tau;
    }
  }
}

TEST(WindowTree, NearestWithOtherLabelIsTheNearestRowOfAnotherLabel) {
  const World w = Sessions(4, 7);
  const WindowedRows rows(w.x, w.offsets, 5);
  const WindowTree tree(rows);
  std::vector<int> label(rows.size());
  for (int r = 0; r < rows.size(); ++r) label[r] = (r / 10) % 3;
  const std::vector<int> node_label = tree.NodeLabels(label);
  WindowTree::Scratch scratch;
  for (int i = 0; i < rows.size(); ++i) {
    int best = -1;
    double best_d = 0;
    for (int j = 0; j < rows.size(); ++j) {
      if (label[j] == label[i]) continue;
      const double d = rows.Distance(i, j);
      if (best < 0 || d < best_d) {
        best = j;
        best_d = d;
      }
    }
    const auto [j, d] = tree.NearestWithOtherLabel(i, label, node_label, 1e300, scratch);
    ASSERT_EQ(j, best) << "query " << i;
    EXPECT_EQ(d, best_d);
    // Nothing nearer than a bound: none.
    EXPECT_EQ(tree.NearestWithOtherLabel(i, label, node_label, best_d, scratch).first, -1);
  }
}

TEST(WindowTree, BudgetStopsTheStreamAndSaysSo) {
  const World w = Sessions(5, 7);
  const WindowedRows rows(w.x, w.offsets, 5);
  const WindowTree tree(rows);
  WindowTree::Scratch scratch;
  WindowTree::Stream stream(tree, scratch, 30, 30, 30, 10);
  int j = 0, count = 0;
  double d = 0, last = 0;
  while (stream.Next(&j, &d)) {
    EXPECT_GE(d, last);
    last = d;
    ++count;
  }
  EXPECT_TRUE(stream.budget_spent());
  EXPECT_LT(count, rows.size() - 1);
  EXPECT_LE(scratch.evaluated, 10 + 16);
}

}  // namespace
}  // namespace demoplan
