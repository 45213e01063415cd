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

// The restarted search: a basis Q of `steps` blocks of `block` orthonormal
// columns per cycle (at most half the space), its image A Q, the projected
// matrix T = Q' A Q (one block column added per step), the block to add
// next (with its image when already known), and the latest Ritz vectors
// and their images.
struct KrylovSpace {
  int block = 0, steps = 0, width = 0;
  Eigen::MatrixXd basis, images;
  Eigen::MatrixXd t;
  Eigen::MatrixXd current;
  Eigen::MatrixXd current_image;  // A current, when already known
  VectorBlock x, y;               // the operator's argument and result
  Eigen::MatrixXd ritz, ritz_image;
};

// The space before the first pass: the start block, orthonormalised.
KrylovSpace StartSpace(int n, int block, const Eigen::MatrixXd& start) {
  KrylovSpace space;
  space.block = block;
  space.steps = std::max(2, std::min(10, n / (2 * block)));
  space.width = block * space.steps;
  space.basis.resize(n, space.width);
  space.images.resize(n, space.width);
  space.current = StartBlock(n, block);
  if (start.size() > 0) {
    if (start.rows() != n || start.cols() != block) {
      throw std::logic_error("BlockKrylovEigenpairs: the start block must be n x block");
    }
    // A given column replaces the pseudo-random one unless it is zero or
    // not finite: a start that knows only some directions leaves the
    // others zero, and they keep their pseudo-random columns.
    for (int c = 0; c < block; ++c) {
      const double norm = start.col(c).norm();
      if (norm > 0 && std::isfinite(norm)) space.current.col(c) = start.col(c) / norm;
    }
  }
  Orthonormalise(&space.current, space.basis.leftCols(0));
  space.x.resize(n, block);
  space.y.resize(n, block);
  space.t.resize(space.width, space.width);
  return space;
}

// Step s puts the current block into the basis with its image: the one
// known from the restart, or a pass over the operator.
void AddBlock(int s, const BlockProduct& product, KrylovSpace* space, int* passes) {
  const int filled = s * space->block;
  space->basis.middleCols(filled, space->block) = space->current;
  if (s == 0 && space->current_image.size() > 0) {
    space->images.middleCols(filled, space->block) = space->current_image;
    return;
  }
  // A pass over a large operator takes a while: a requested interrupt
  // stops the solver before the next one.
  if (InterruptRequested()) throw Cancelled();
  space->x = space->current;
  product(space->x, &space->y);
  ++*passes;
  space->images.middleCols(filled, space->block) = space->y;
}

// T's block column (and row) of step s, its diagonal block symmetrised.
void ProjectBlock(int s, KrylovSpace* space) {
  const int block = space->block, filled = s * block, m = filled + block;
  const Eigen::MatrixXd column =
      space->basis.leftCols(m).transpose() * space->images.middleCols(filled, block);
  space->t.block(0, filled, m, block) = column;
  space->t.block(filled, 0, block, filled) = column.topRows(filled).transpose();
  space->t.block(filled, filled, block, block) =
      0.5 * (column.bottomRows(block) + column.bottomRows(block).transpose());
}

// Rayleigh-Ritz over the first m basis columns: the `block` largest Ritz
// values, descending, with their vectors and images in space->ritz and
// space->ritz_image; the largest |Ritz value| so far in norm_estimate.
Eigen::VectorXd RayleighRitz(int m, KrylovSpace* space, double* norm_estimate) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(space->t.topLeftCorner(m, m));
  if (eig.info() != Eigen::Success) throw std::runtime_error("block Krylov: Rayleigh-Ritz failed");
  *norm_estimate =
      std::max({*norm_estimate, std::abs(eig.eigenvalues()[0]), std::abs(eig.eigenvalues()[m - 1])});
  const int block = space->block;
  Eigen::MatrixXd top(m, block);
  Eigen::VectorXd values(block);
  for (int k = 0; k < block; ++k) {
    top.col(k) = eig.eigenvectors().col(m - 1 - k);
    values[k] = eig.eigenvalues()[m - 1 - k];
  }
  space->ritz.noalias() = space->basis.leftCols(m) * top;
  space->ritz_image.noalias() = space->images.leftCols(m) * top;
  return values;
}

// The residual check of the first `count` Ritz pairs (BlockEigenpairs::residual).
double RitzResidual(const KrylovSpace& space, const Eigen::VectorXd& values, int count,
                    double norm_estimate) {
  double residual = 0;
  for (int i = 0; i < count; ++i) {
    const double r = (space.ritz_image.col(i) - values[i] * space.ritz.col(i)).norm();
    residual = std::max(residual, r / std::max(std::abs(values[i]), 1e-2 * norm_estimate));
  }
  return residual;
}

// The block after step s: step s's image, orthonormalised against the basis.
void NextBlock(int s, KrylovSpace* space) {
  const int filled = s * space->block;
  space->current = space->images.middleCols(filled, space->block);
  Orthonormalise(&space->current, space->basis.leftCols(filled + space->block));
}

// Restart from the Ritz vectors, whose image is known: A (Q Y) = (A Q) Y.
// They are orthonormal up to rounding; a Cholesky QR restores that exactly
// and applies the same change to their image.
void RestartFromRitz(KrylovSpace* space) {
  const Eigen::MatrixXd gram = space->ritz.transpose() * space->ritz;
  Eigen::LLT<Eigen::MatrixXd> llt(gram);
  if (llt.info() != Eigen::Success) throw std::runtime_error("block Krylov: lost orthogonality");
  const Eigen::MatrixXd upper = llt.matrixU();
  space->current = upper.triangularView<Eigen::Upper>().solve<Eigen::OnTheRight>(space->ritz);
  space->current_image = upper.triangularView<Eigen::Upper>().solve<Eigen::OnTheRight>(space->ritz_image);
}

}  // namespace

BlockEigenpairs BlockKrylovEigenpairs(int n, int count, int block, const BlockProduct& product,
                                      double tolerance, int max_passes, const Eigen::MatrixXd& start) {
  if (count < 1 || block < count || n < 2 * block) {
    throw std::logic_error("BlockKrylovEigenpairs: needs 1 <= count <= block <= n / 2");
  }
  KrylovSpace space = StartSpace(n, block, start);
  BlockEigenpairs result;
  double norm_estimate = 0;
  for (;;) {
    for (int s = 0; s < space.steps; ++s) {
      AddBlock(s, product, &space, &result.passes);
      ProjectBlock(s, &space);
      // Rayleigh-Ritz over the basis so far: converged pairs end the search
      // at once, so it is done after every pass.
      const Eigen::VectorXd values = RayleighRitz((s + 1) * block, &space, &norm_estimate);
      result.residual = RitzResidual(space, values, count, norm_estimate);
      if (!(result.residual > tolerance)) {
        result.values = values.head(count);
        result.vectors = space.ritz.leftCols(count);
        return result;
      }
      if (result.passes >= max_passes) {
        throw std::runtime_error("block Krylov: " + std::to_string(count) +
                                 " eigenpairs not converged after " + std::to_string(result.passes) +
                                 " passes (relative residual " + std::to_string(result.residual) + ")");
      }
      if (s + 1 < space.steps) NextBlock(s, &space);
    }
    RestartFromRitz(&space);
  }
}

}  // namespace demoplan
