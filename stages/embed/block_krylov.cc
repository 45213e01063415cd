#include "stages/embed/block_krylov.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "common/interrupt.h"
#include "common/reporter.h"

namespace demoplan {
namespace {

// A fixed pseudo-random n x b block, entries uniform in [-1, 1) (splitmix64,
// the same on every platform).
Eigen::MatrixXd StartBlock(int n, int b) {
  Eigen::MatrixXd x(n, b);
  std::uint64_t state = 0xb10c4b1010cULL;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    x.data()[i] = static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
  }
  return x;
}

// Makes the columns of w orthonormal and orthogonal to the (orthonormal)
// columns of q: projection and Householder QR, twice ("twice is enough",
// Giraud et al. 2005), a third time if a column was nearly inside span(q)
// (the block has become invariant, e.g. for a low-rank matrix: the QR then
// fills in arbitrary orthonormal directions, which Rayleigh-Ritz accepts).
void Orthonormalise(Eigen::MatrixXd* w, const Eigen::Ref<const Eigen::MatrixXd>& q) {
  const Eigen::Index n = w->rows(), b = w->cols();
  for (int round = 0; round < 4; ++round) {
    if (q.cols() > 0) w->noalias() -= q * (q.transpose() * *w);
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(*w);
    *w = qr.householderQ() * Eigen::MatrixXd::Identity(n, b);
    if (round >= 1) {
      const double off = q.cols() > 0 ? (q.transpose() * *w).cwiseAbs().maxCoeff() : 0.0;
      if (off < 1e-13) return;
    }
  }
  throw std::runtime_error("block Krylov: could not extend an orthonormal basis");
}

}  // namespace

BlockEigenpairs BlockKrylovEigenpairs(int n, int count, int block, const BlockProduct& product,
                                      double tolerance, int max_passes) {
  if (count < 1 || block < count || n < 2 * block) {
    throw std::logic_error("BlockKrylovEigenpairs: needs 1 <= count <= block <= n / 2");
  }
  // Blocks per restart cycle: the basis holds at most half the space.
  const int steps = std::max(2, std::min(10, n / (2 * block)));
  const int width = block * steps;
  Eigen::MatrixXd basis(n, width), images(n, width);
  Eigen::MatrixXd current = StartBlock(n, block);
  Orthonormalise(&current, basis.leftCols(0));
  Eigen::MatrixXd current_image;  // A current, when already known
  VectorBlock x(n, block), y(n, block);
  BlockEigenpairs result;
  double norm_estimate = 0;
  // The projected matrix T = Q' A Q, one block column added per step.
  Eigen::MatrixXd t(width, width);
  Eigen::MatrixXd ritz, ritz_image;
  for (;;) {
    for (int s = 0; s < steps; ++s) {
      const int filled = s * block, m = filled + block;
      basis.middleCols(filled, block) = current;
      if (s == 0 && current_image.size() > 0) {
        images.middleCols(filled, block) = current_image;
      } else {
        // A pass over a large operator takes a while: a requested
        // interrupt stops the solver before the next one.
        if (InterruptRequested()) throw Cancelled();
        x = current;
        product(x, &y);
        ++result.passes;
        images.middleCols(filled, block) = y;
      }
      const Eigen::MatrixXd column = basis.leftCols(m).transpose() * images.middleCols(filled, block);
      t.block(0, filled, m, block) = column;
      t.block(filled, 0, block, filled) = column.topRows(filled).transpose();
      t.block(filled, filled, block, block) =
          0.5 * (column.bottomRows(block) + column.bottomRows(block).transpose());
      // Rayleigh-Ritz over the basis so far: converged pairs end the search
      // at once, so it is done after every pass.
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(t.topLeftCorner(m, m));
      if (eig.info() != Eigen::Success) throw std::runtime_error("block Krylov: Rayleigh-Ritz failed");
      norm_estimate = std::max({norm_estimate, std::abs(eig.eigenvalues()[0]),
                                std::abs(eig.eigenvalues()[m - 1])});
      Eigen::MatrixXd top(m, block);
      Eigen::VectorXd values(block);
      for (int k = 0; k < block; ++k) {
        top.col(k) = eig.eigenvectors().col(m - 1 - k);
        values[k] = eig.eigenvalues()[m - 1 - k];
      }
      ritz.noalias() = basis.leftCols(m) * top;
      ritz_image.noalias() = images.leftCols(m) * top;
      result.residual = 0;
      for (int i = 0; i < count; ++i) {
        const double r = (ritz_image.col(i) - values[i] * ritz.col(i)).norm();
        result.residual =
            std::max(result.residual, r / std::max(std::abs(values[i]), 1e-2 * norm_estimate));
      }
      if (!(result.residual > tolerance)) {
        result.values = values.head(count);
        result.vectors = ritz.leftCols(count);
        return result;
      }
      if (result.passes >= max_passes) {
        throw std::runtime_error("block Krylov: " + std::to_string(count) +
                                 " eigenpairs not converged after " + std::to_string(result.passes) +
                                 " passes (relative residual " + std::to_string(result.residual) + ")");
      }
      if (s + 1 < steps) {
        current = images.middleCols(filled, block);
        Orthonormalise(&current, basis.leftCols(m));
      }
    }
    // Restart from the Ritz vectors, whose image is known: A (Q Y) = (A Q) Y.
    // They are orthonormal up to rounding; a Cholesky QR restores that
    // exactly and applies the same change to their image.
    const Eigen::MatrixXd gram = ritz.transpose() * ritz;
    Eigen::LLT<Eigen::MatrixXd> llt(gram);
    if (llt.info() != Eigen::Success) throw std::runtime_error("block Krylov: lost orthogonality");
    const Eigen::MatrixXd upper = llt.matrixU();
    current = upper.triangularView<Eigen::Upper>().solve<Eigen::OnTheRight>(ritz);
    current_image = upper.triangularView<Eigen::Upper>().solve<Eigen::OnTheRight>(ritz_image);
  }
}

}  // namespace demoplan
