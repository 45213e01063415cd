#ifndef DEMOPLAN_STAGES_EMBED_BLOCK_KRYLOV_H_
#define DEMOPLAN_STAGES_EMBED_BLOCK_KRYLOV_H_

#include <functional>

#include <Eigen/Core>

namespace demoplan {

// A block of vectors, one row per coordinate: row j holds the j-th entry of
// every vector, so that a product reading the matrix once updates the whole
// block from each matrix element.
using VectorBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// y = A x for a symmetric n x n operator A and a block x (n x b).
using BlockProduct = std::function<void(const VectorBlock& x, VectorBlock* y)>;

struct BlockEigenpairs {
  Eigen::VectorXd values;   // count, descending
  Eigen::MatrixXd vectors;  // n x count, orthonormal columns
  // Passes over the operator (block products) taken.
  int passes = 0;
  // The residual check on the returned pairs:
  // max_i ||A v_i - l_i v_i|| / max(|l_i|, 1e-2 ||A||), with ||A|| estimated
  // by the largest |Ritz value| seen. Each l_i is then within
  // residual * max(|l_i|, 1e-2 ||A||) of some eigenvalue of A. It does not
  // show that no larger eigenvalue was missed: that rests on the Krylov
  // space from the start block containing its direction.
  double residual = 0;
};

// The `count` algebraically largest eigenpairs of a symmetric operator by a
// restarted block Krylov method (block Lanczos with full reorthogonalisation:
// Golub & Underwood 1977; Rayleigh-Ritz over the whole basis). Each pass
// multiplies a block of `block` vectors, so the operator is read once per
// pass for all of them. The start block is `start` (n x block) when given,
// for instance approximate eigenvectors, which save passes; a zero or
// non-finite column of it, or the whole block when none is given, is a
// fixed pseudo-random one, so the result is deterministic. Stops when every wanted Ritz pair's residual norm
// is at most `tolerance` (relative as in BlockEigenpairs::residual); throws
// std::runtime_error after `max_passes` passes without that, and Cancelled
// (common/reporter.h) before a pass once an interrupt was requested.
BlockEigenpairs BlockKrylovEigenpairs(int n, int count, int block, const BlockProduct& product,
                                      double tolerance = 1e-10, int max_passes = 400,
                                      const Eigen::MatrixXd& start = Eigen::MatrixXd());

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_EMBED_BLOCK_KRYLOV_H_
