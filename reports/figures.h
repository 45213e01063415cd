#ifndef DEMOPLAN_REPORTS_FIGURES_H_
#define DEMOPLAN_REPORTS_FIGURES_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "reports/plot.h"
#include "schemas/liftmap.h"
#include "schemas/regions.h"
#include "schemas/residual.h"
#include "schemas/safeset.h"

namespace demoplan {

// The report's figures (Melchior & Simmons, figs. 3-8), each drawn from
// plain data so that tests can build their own. Every function returns the
// finished figure as PNG and SVG.

// The demonstrations as 2-D paths, one per session, in one space. A
// session's colour is plot::Palette(index) in every figure, so figures
// side by side match.
struct SessionPaths {
  std::vector<std::string> labels;     // legend text per session
  std::vector<Eigen::MatrixX2d> paths;  // samples x 2, in time order
  int size() const { return static_cast<int>(paths.size()); }
};

// A planned path in the planning space, or projected into another space.
struct PathInSpace {
  std::string label;
  Eigen::MatrixX2d points;
};

// Fig. 4: the 2-D SVD projection of the demonstrations (start and end of
// each marked), the ST-Isomap correspondences as thin links, and planned
// paths as squares.
struct ProjectionFigureData {
  std::string title = "SVD projection with ST-Isomap correspondences";
  SessionPaths sessions;
  std::vector<plot::Segment> links;
  std::vector<PathInSpace> plans;
};
plot::Rendered ProjectionFigure(const ProjectionFigureData& data);

// Fig. 5: embeddings side by side (SVD, Isomap, ST-Isomap), the same
// colour per session in every panel.
struct EmbeddingPanel {
  std::string title;
  SessionPaths sessions;  // only .paths are used; labels come from `labels`
};
plot::Rendered EmbeddingsFigure(const std::vector<EmbeddingPanel>& panels,
                         const std::vector<std::string>& session_labels);

// Fig. 6: the Delaunay triangulation of the planning space, with the
// demonstrations over it.
plot::Rendered TriangulationFigure(const LiftMapData& lift, const SessionPaths& sessions,
                            const std::string& title);

// Figs. 3 and 7: the regions of the safe area, a colour per region, the
// goal region, exit boundaries and the centre of each exit boundary, with
// the demonstrations and planned paths. Region numbers are placed where
// they do not overlap; those that fit nowhere are left out and counted.
struct RegionsFigureData {
  std::string title = "Regions for sequential composition";
  const Regions* regions = nullptr;
  const SafeSet* safeset = nullptr;  // optional: safe cells outside every region
  SessionPaths sessions;
  std::vector<PathInSpace> plans;
};
// Where the region numbers go: each at the deepest cell of its region
// whose label box (half-sizes in data units for `pixels_per_unit`) does
// not overlap a number placed before; regions with no such cell are
// counted in `left_out`.
struct RegionNumber {
  int region = 0;
  std::string text;  // "goal" for region 0
  Eigen::Vector2d at;
  double half_width = 0, half_height = 0;
};
std::vector<RegionNumber> PlaceRegionNumbers(const Regions& regions, double pixels_per_unit, int* left_out);

// `numbers_left_out`, when given, receives how many region numbers found
// no free place.
plot::Rendered RegionsFigure(const RegionsFigureData& data, int* numbers_left_out = nullptr);

// Fig. 8: residual variance against dimensionality, one panel over every
// point and one per demonstrator group, a line style per method, the elbow
// marked.
plot::Rendered ResidualFigure(const Residuals& residuals);

// A lifted plan against the demonstrations, one panel per joint over time,
// the region beyond each joint limit shaded.
struct TimedPath {
  std::string label;
  Eigen::VectorXd time_s;  // from the path's start
  Eigen::MatrixXd q;       // samples x channels
};
struct LiftedPlanFigureData {
  std::string title = "Lifted plan against the demonstrations";
  std::vector<std::string> channel_names;
  std::vector<std::string> channel_units;
  Eigen::VectorXd lower, upper;  // per channel; NaN where unknown
  std::vector<TimedPath> demonstrations;  // colour per session as elsewhere
  std::vector<TimedPath> plans;
  // Per plan, the index of the demonstration it starts from (-1: none).
  // Where any is given, those demonstrations are drawn in their colour and
  // the others in grey, so a plan can be read against its own.
  std::vector<int> own_demonstration;
};
plot::Rendered LiftedPlanFigure(const LiftedPlanFigureData& data);

// The skill assessment: each demonstrator's own residual-variance curve
// (ST-Isomap over their sessions alone), coloured by label, and the
// scores.
struct DemonstratorCurve {
  std::string demonstrator;
  std::string label;  // skill label, "" when none
  std::vector<double> residual;  // R(d), d = 1..dmax
  double score = 0;
};
plot::Rendered AssessmentFigure(const std::vector<DemonstratorCurve>& demonstrators);

// Each demonstrator's skill features against their level: one panel per
// feature, the levels as rows (lowest at the bottom), each demonstrator a
// marker in its label's colour; without levels, one row per label.
struct FeaturePanel {
  std::string title;           // e.g. "task_time [s], AUC 0.94"
  std::vector<double> values;  // per demonstrator; NaN when not measured
};
struct AssessmentFeaturesData {
  std::vector<std::string> labels;  // per demonstrator, "" when none
  std::vector<std::string> levels;  // ordered, lowest first; empty: rows by label
  std::vector<FeaturePanel> panels;
};
plot::Rendered AssessmentFeaturesFigure(const AssessmentFeaturesData& data);

// Planned path i's colour and marker, the same in every figure, apart
// from the sessions' palette.
plot::Style PlanStyle(int i);

// The waypoint rule in words ("compromise between the exit boundary's
// centre and its nearest visible point").
std::string WaypointPolicyText(const std::string& policy);

// The style of each embedding method in every figure.
plot::Style MethodStyle(const std::string& method);
std::string MethodTitle(const std::string& method);  // "ST-Isomap"

}  // namespace demoplan

#endif  // DEMOPLAN_REPORTS_FIGURES_H_
