#ifndef DEMOPLAN_TESTING_MANIFOLDS_H_
#define DEMOPLAN_TESTING_MANIFOLDS_H_

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/QR>

// Synthetic manifolds shared by the oracle tests and the embedding
// benchmark. Deterministic for a seed (raw 64-bit draws, no library
// distributions).
namespace demoplan::manifolds {

inline double Uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

inline double Normal(std::mt19937_64& rng) {
  const double u = Uniform(rng) + 1e-300, v = Uniform(rng);
  return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * v);
}

// The swiss roll of Tenenbaum et al. (as scikit-learn's make_swiss_roll):
// t = 1.5 pi (1 + 2u), height 21 v; (t cos t, height, t sin t).
inline Eigen::MatrixXd SwissRoll(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd x(n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = 1.5 * M_PI * (1 + 2 * Uniform(rng));
    const double h = 21 * Uniform(rng);
    x.row(i) << t * std::cos(t), h, t * std::sin(t);
  }
  return x;
}

// A random rotation of R^dims (QR of a Gaussian matrix, signs fixed).
inline Eigen::MatrixXd RandomRotation(int dims, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd g(dims, dims);
  for (int i = 0; i < dims * dims; ++i) g.data()[i] = Normal(rng);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  Eigen::MatrixXd q = qr.householderQ();
  const Eigen::MatrixXd r = qr.matrixQR().triangularView<Eigen::Upper>();
  for (int c = 0; c < dims; ++c) {
    if (r(c, c) < 0) q.col(c) *= -1;
  }
  return q;
}

// The benchmark's 7-D swiss roll: the 3-D roll, 4 zero columns, turned by
// a random rotation.
inline Eigen::MatrixXd SwissRoll7(int n, std::uint64_t seed) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(n, 7);
  x.leftCols(3) = SwissRoll(n, seed);
  return x * RandomRotation(7, seed + 1).transpose();
}

// A 7-D data set: the S-curve (2-D manifold in 3-D) with four further
// channels of small independent noise, turned by a random rotation.
inline Eigen::MatrixXd NoisySCurve7(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd x(n, 7);
  for (int i = 0; i < n; ++i) {
    const double t = 3 * M_PI * (Uniform(rng) - 0.5);
    const double h = 2 * Uniform(rng);
    x(i, 0) = std::sin(t);
    x(i, 1) = h;
    x(i, 2) = (t < 0 ? -1 : 1) * (std::cos(t) - 1);
    for (int c = 3; c < 7; ++c) x(i, c) = 0.02 * Normal(rng);
  }
  return x * RandomRotation(7, seed + 1).transpose();
}

}  // namespace demoplan::manifolds

#endif  // DEMOPLAN_TESTING_MANIFOLDS_H_
