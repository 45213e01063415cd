#ifndef DEMOPLAN_REPORTS_SWEEP_FIGURE_H_
#define DEMOPLAN_REPORTS_SWEEP_FIGURE_H_

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/plot.h"

namespace demoplan {

// The sweep report's figure: residual variance R(2) against the swept
// parameter, a panel per method, a line per dataset (and per value of any
// other grid parameter), with +-2 standard-error bars.

// One run of a sweep: its dataset, its grid values and its summary.json.
struct SweepPoint {
  std::string dataset;
  nlohmann::json grid;  // parameter -> value
  nlohmann::json summary;
};

struct SweepSeries {
  std::string label;  // "planar-slot" or "planar-slot, planning.embedding = isomap"
  std::vector<double> x;
  std::map<std::string, std::vector<double>> r2, stderr_r2;  // method -> per x
};

struct SweepFigureData {
  std::string parameter;                // the x axis
  std::vector<std::string> categories;  // x labels when the values are not numbers
  std::vector<SweepSeries> series;
};

// The x axis is the first grid parameter taking more than one value
// (numeric values in order, else categories in order of appearance).
SweepFigureData SweepFigureDataOf(const std::vector<SweepPoint>& points);

plot::Rendered SweepFigure(const SweepFigureData& data);

}  // namespace demoplan

#endif  // DEMOPLAN_REPORTS_SWEEP_FIGURE_H_
