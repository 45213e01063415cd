// Isomap against scikit-learn (the independent reference): the same points,
// the same k, compared on geodesic distances, embedding and residual
// variance.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"
#include "stages/residual/residual.h"
#include "testing/manifolds.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

struct Sklearn {
  Eigen::MatrixXd dist;       // dist_matrix_
  Eigen::MatrixXd embedding;  // embedding_
  std::vector<double> rv;     // numpy's residual variance, d = 1..dims
};

Eigen::MatrixXd ReadBinary(const std::string& path, Eigen::Index rows, Eigen::Index cols) {
  std::ifstream in(path, std::ios::binary);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(rows, cols);
  in.read(reinterpret_cast<char*>(m.data()), static_cast<std::streamsize>(sizeof(double) * m.size()));
  EXPECT_TRUE(in.good()) << path;
  return m;
}

Sklearn RunSklearn(const Eigen::MatrixXd& x, int k, int dims, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("demoplan_oracle_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string points = (dir / (name + ".csv")).string();
  {
    std::ofstream out(points);
    out.precision(17);
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      for (Eigen::Index c = 0; c < x.cols(); ++c) out << (c ? "," : "") << x(i, c);
      out << "\n";
    }
  }
  const std::string prefix = (dir / name).string();
  const std::string command = std::string(DEMOPLAN_PYTHON3) + " " + DEMOPLAN_SOURCE_DIR +
                              "/tests/oracle/isomap_oracle.py " + points + " " + std::to_string(k) +
                              " " + std::to_string(dims) + " " + prefix + " > /dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  Sklearn s;
  s.dist = ReadBinary(prefix + ".dist", x.rows(), x.rows());
  s.embedding = ReadBinary(prefix + ".emb", x.rows(), dims);
  std::ifstream rv(prefix + ".rv");
  for (double v; rv >> v;) s.rv.push_back(v);
  fs::remove_all(dir);
  return s;
}

// || A R - B || / || B || for the best orthogonal R (rotation or
// reflection), both centred.
double ProcrustesResidual(Eigen::MatrixXd a, Eigen::MatrixXd b) {
  a.rowwise() -= a.colwise().mean();
  b.rowwise() -= b.colwise().mean();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a.transpose() * b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return (a * (svd.matrixU() * svd.matrixV().transpose()) - b).norm() / b.norm();
}

void ExpectAgreesWithSklearn(const Eigen::MatrixXd& x, const std::string& name) {
  constexpr int k = 10, dims = 2;
  NeighboursOptions no;
  no.k = k;
  no.connect = "error";
  const NeighbourGraph graph = BuildSpatialGraph(x, no, SilentReporter());
  const Sklearn sk = RunSklearn(x, k, dims, name);
  ASSERT_EQ(sk.rv.size(), static_cast<std::size_t>(dims));

  const GeodesicMatrix ours = AllPairsGeodesics(graph, "isomap", SilentReporter());
  double worst = 0;
  for (int i = 0; i < ours.size(); ++i) {
    for (int j = 0; j < ours.size(); ++j) {
      if (i == j) continue;
      worst = std::max(worst, std::abs(ours(i, j) - sk.dist(i, j)) / sk.dist(i, j));
    }
  }
  EXPECT_LT(worst, 1e-6) << name << ": largest relative geodesic difference";

  EmbedOptions eo;
  eo.dims = dims;
  eo.landmarks = 0;
  const MethodEmbedding embedding = EmbedGraph(graph, eo, SilentReporter());
  EXPECT_EQ(embedding.info["mode"], "exact");
  EXPECT_LT(ProcrustesResidual(embedding.coords, sk.embedding), 1e-6) << name;

  const ResidualCurve rv = GraphResidualVariance(graph, embedding, ResidualOptions{}, SilentReporter());
  for (int d = 0; d < dims; ++d) {
    EXPECT_NEAR(rv.r[d], sk.rv[d], 1e-6) << name << ", d = " << d + 1;
  }
}

TEST(IsomapOracle, SwissRollAgreesWithScikitLearn) {
  ExpectAgreesWithSklearn(manifolds::SwissRoll(1000, 11), "swiss_roll");
}

TEST(IsomapOracle, SevenDimensionalDataAgreesWithScikitLearn) {
  ExpectAgreesWithSklearn(manifolds::NoisySCurve7(1000, 12), "s_curve_7d");
}

}  // namespace
}  // namespace demoplan
