#include "stages/embed/block_krylov.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "common/interrupt.h"
#include "common/reporter.h"

namespace demoplan {
namespace {

// Q diag(spectrum) Q' with a seeded random orthogonal Q.
Eigen::MatrixXd WithSpectrum(const Eigen::VectorXd& spectrum, unsigned seed) {
  const Eigen::Index n = spectrum.size();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd g(n, n);
  for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = normal(rng);
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(g).householderQ();
  return q * spectrum.asDiagonal() * q.transpose();
}

BlockProduct Dense(const Eigen::MatrixXd& a) {
  return [&a](const VectorBlock& x, VectorBlock* y) { *y = a * x; };
}

// Compares with the full decomposition (Eigen's SelfAdjointEigenSolver):
// eigenvalues to `tol` of the largest magnitude, eigenvectors by their
// angle where the eigenvalue is separated from its neighbours. Returns the
// passes the solver took from `start` (empty: its own start block).
int ExpectTopEigenpairs(const Eigen::MatrixXd& a, int count, int block, const std::string& what,
                        const Eigen::MatrixXd& start = Eigen::MatrixXd()) {
  const int n = static_cast<int>(a.rows());
  const BlockEigenpairs got = BlockKrylovEigenpairs(n, count, block, Dense(a), 1e-10, 400, start);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ref(a);
  const Eigen::VectorXd& l = ref.eigenvalues();
  const double scale = l.cwiseAbs().maxCoeff();
  if (got.values.size() != count) {
    ADD_FAILURE() << what << ": " << got.values.size() << " eigenvalues, not " << count;
    return got.passes;
  }
  EXPECT_LE(got.residual, 1e-10) << what;
  EXPECT_GT(got.passes, 0) << what;
  // Orthonormal.
  EXPECT_LT((got.vectors.transpose() * got.vectors - Eigen::MatrixXd::Identity(count, count))
                .cwiseAbs().maxCoeff(), 1e-12) << what;
  for (int i = 0; i < count; ++i) {
    const double want = l[n - 1 - i];
    EXPECT_NEAR(got.values[i], want, 1e-10 * scale) << what << ", eigenvalue " << i;
    // The residual check is what it says: the residual norm of the pair.
    const double r = (a * got.vectors.col(i) - got.values[i] * got.vectors.col(i)).norm();
    EXPECT_LE(r, 1.01e-10 * std::max(std::abs(got.values[i]), 1e-2 * scale) + 1e-14 * scale) << what;
    const double gap = std::min(i > 0 ? l[n - i] - want : INFINITY, want - l[n - 2 - i]);
    if (gap > 1e-3 * scale) {
      const double cosine = std::abs(got.vectors.col(i).dot(ref.eigenvectors().col(n - 1 - i)));
      EXPECT_NEAR(cosine, 1.0, 1e-9) << what << ", eigenvector " << i;
    }
  }
  return got.passes;
}

TEST(BlockKrylov, RandomSymmetricMatricesMatchTheDenseSolver) {
  // Wigner matrices: the spectrum is a semicircle, negative eigenvalues as
  // large as the positive ones, and the top ones close together.
  for (unsigned seed : {1u, 2u, 3u}) {
    for (int n : {100, 301}) {
      std::mt19937_64 rng(seed);
      std::normal_distribution<double> normal;
      Eigen::MatrixXd g(n, n);
      for (Eigen::Index i = 0; i < g.size(); ++i) g.data()[i] = normal(rng);
      const Eigen::MatrixXd a = 0.5 * (g + g.transpose());
      ExpectTopEigenpairs(a, 4, 8, "wigner n = " + std::to_string(n) + " seed " + std::to_string(seed));
    }
  }
}

TEST(BlockKrylov, SpectraOfDistanceMatricesMatchTheDenseSolver) {
  const int n = 400;
  for (unsigned seed : {4u, 5u}) {
    // Geometric decay, as the MDS of a manifold has.
    Eigen::VectorXd decay(n);
    for (int i = 0; i < n; ++i) decay[i] = std::pow(0.7, i) * (i % 7 == 3 ? -0.5 : 1.0);
    ExpectTopEigenpairs(WithSpectrum(decay, seed), 10, 16, "decay seed " + std::to_string(seed));
    // Rank 3 (points in a 3-D space): the other wanted eigenvalues are zero
    // and the Krylov space becomes invariant after one block.
    Eigen::VectorXd rank3 = Eigen::VectorXd::Zero(n);
    rank3.head(3) << 5, 2, 1;
    ExpectTopEigenpairs(WithSpectrum(rank3, seed), 6, 8, "rank 3 seed " + std::to_string(seed));
    // A tight cluster at the top and a large negative eigenvalue
    // (non-Euclidean geodesics give those).
    Eigen::VectorXd cluster = Eigen::VectorXd::LinSpaced(n, -0.1, 0.1);
    cluster.head(5) << 1, 1 - 1e-6, 1 - 2e-6, 0.5, 0.25;
    cluster[n - 1] = -0.9;
    ExpectTopEigenpairs(WithSpectrum(cluster, seed), 5, 8, "cluster seed " + std::to_string(seed));
  }
}

TEST(BlockKrylov, AStartNearTheAnswerSavesPassesAndChangesNoResult) {
  const int n = 400, count = 10, block = 16;
  Eigen::VectorXd decay(n);
  for (int i = 0; i < n; ++i) decay[i] = 1.0 / (1 + i);
  const Eigen::MatrixXd a = WithSpectrum(decay, 6);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ref(a);
  // The top `block` eigenvectors, each disturbed by 1e-3 of noise.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd near(n, block);
  for (int c = 0; c < block; ++c) {
    near.col(c) = ref.eigenvectors().col(n - 1 - c);
    for (int r = 0; r < n; ++r) near(r, c) += 1e-3 * normal(rng);
  }
  const int own = ExpectTopEigenpairs(a, count, block, "own start");
  const int given = ExpectTopEigenpairs(a, count, block, "near start", near);
  EXPECT_LT(given, own) << given << " " << own;
  // Zero and non-finite columns are the solver's own pseudo-random ones.
  Eigen::MatrixXd partial = near;
  partial.rightCols(block - 4).setZero();
  partial(0, 2) = NAN;
  ExpectTopEigenpairs(a, count, block, "partial start", partial);
  EXPECT_THROW(BlockKrylovEigenpairs(n, count, block, Dense(a), 1e-10, 400, near.leftCols(8)), std::logic_error);
}

TEST(BlockKrylov, HandComputedPath) {
  // The path graph's Laplacian minus 2I has the eigenvalues
  // -2 + 2 - 2 cos(pi k / n) = -2 cos(pi k / n), k = 0..n-1 (a standard
  // result); the largest are -2 cos(pi k / n) for k = n-1, n-2, ...
  const int n = 64;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    a(i, i) = (i == 0 || i == n - 1 ? 1 : 2) - 2;
    if (i + 1 < n) a(i, i + 1) = a(i + 1, i) = -1;
  }
  const BlockEigenpairs got = BlockKrylovEigenpairs(n, 3, 8, Dense(a));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(got.values[i], -2 * std::cos(M_PI * (n - 1 - i) / n), 1e-10) << i;
  }
}

TEST(BlockKrylov, IsDeterministicAndSaysWhenItDoesNotConverge) {
  Eigen::VectorXd spectrum = Eigen::VectorXd::LinSpaced(300, 0, 1);
  const Eigen::MatrixXd a = WithSpectrum(spectrum, 9);
  const BlockEigenpairs x = BlockKrylovEigenpairs(300, 4, 8, Dense(a));
  const BlockEigenpairs y = BlockKrylovEigenpairs(300, 4, 8, Dense(a));
  EXPECT_EQ(x.values, y.values);
  EXPECT_EQ(x.vectors, y.vectors);
  EXPECT_EQ(x.passes, y.passes);
  EXPECT_THROW(BlockKrylovEigenpairs(300, 4, 8, Dense(a), 1e-10, 2), std::runtime_error);
  EXPECT_THROW(BlockKrylovEigenpairs(10, 4, 8, Dense(a)), std::logic_error);
}

TEST(BlockKrylov, StopsWhenAnInterruptIsRequested) {
  const Eigen::MatrixXd a = WithSpectrum(Eigen::VectorXd::LinSpaced(300, 0, 1), 10);
  int passes = 0;
  const BlockProduct counting = [&](const VectorBlock& x, VectorBlock* y) {
    ++passes;
    *y = a * x;
  };
  SetInterruptRequested(true);
  EXPECT_THROW(BlockKrylovEigenpairs(300, 4, 8, counting), Cancelled);
  SetInterruptRequested(false);
  EXPECT_EQ(passes, 0);
  EXPECT_NO_THROW(BlockKrylovEigenpairs(300, 4, 8, counting));
  EXPECT_GT(passes, 0);
}

}  // namespace
}  // namespace demoplan
