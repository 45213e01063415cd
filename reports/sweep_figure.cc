#include "reports/sweep_figure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "common/params.h"
#include "reports/figures.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kMethods[] = {"svd", "isomap", "stisomap"};

// R(2) (index 1 of the curve) of `method` in a summary's `key` section.
double SecondOf(const nlohmann::json& summary, const char* key, const std::string& method) {
  const nlohmann::json section = summary.value(key, nlohmann::json::object());
  const nlohmann::json curve = section.value(method, nlohmann::json::array());
  return curve.is_array() && curve.size() >= 2 && curve[1].is_number() ? curve[1].get<double>() : kNaN;
}

std::string SweptParameter(const std::vector<SweepPoint>& points) {
  if (points.empty()) return "";
  for (const auto& [name, unused] : points.front().grid.items()) {
    std::set<std::string> values;
    for (const auto& p : points) values.insert(p.grid.value(name, nlohmann::json()).dump());
    if (values.size() > 1) return name;
  }
  return points.front().grid.empty() ? "" : points.front().grid.begin().key();
}

}  // namespace

SweepFigureData SweepFigureDataOf(const std::vector<SweepPoint>& points) {
  SweepFigureData data;
  data.parameter = SweptParameter(points);
  bool numeric = true;
  for (const auto& p : points) numeric = numeric && p.grid.value(data.parameter, nlohmann::json()).is_number();
  std::map<std::string, std::size_t> series_of;
  for (const auto& p : points) {
    const nlohmann::json value = p.grid.value(data.parameter, nlohmann::json());
    double x = kNaN;
    if (numeric) {
      x = value.get<double>();
    } else {
      const std::string text = FormatParamValue(value);
      auto it = std::find(data.categories.begin(), data.categories.end(), text);
      if (it == data.categories.end()) it = data.categories.insert(data.categories.end(), text);
      x = static_cast<double>(it - data.categories.begin());
    }
    std::string label = p.dataset;
    for (const auto& [name, v] : p.grid.items()) {
      if (name != data.parameter) label += ", " + name + " = " + FormatParamValue(v);
    }
    auto [at, inserted] = series_of.emplace(label, data.series.size());
    if (inserted) data.series.push_back({label, {}, {}, {}});
    SweepSeries& s = data.series[at->second];
    s.x.push_back(x);
    for (const char* m : kMethods) {
      s.r2[m].push_back(SecondOf(p.summary, "residual_variance", m));
      s.stderr_r2[m].push_back(SecondOf(p.summary, "residual_variance_stderr", m));
    }
  }
  // Each series in the order of its x values.
  for (SweepSeries& s : data.series) {
    std::vector<std::size_t> order(s.x.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s.x[a] < s.x[b]; });
    auto permute = [&](std::vector<double>& v) {
      std::vector<double> out;
      for (std::size_t i : order) out.push_back(v[i]);
      v = out;
    };
    permute(s.x);
    for (auto& [m, v] : s.r2) permute(v);
    for (auto& [m, v] : s.stderr_r2) permute(v);
  }
  return data;
}

plot::Rendered SweepFigure(const SweepFigureData& data) {
  plot::Figure figure(1200, 470, 1, 3);
  figure.SetTitle("Residual variance at two dimensions against " + data.parameter);
  for (int panel = 0; panel < 3; ++panel) {
    const std::string method = kMethods[panel];
    plot::Axes& ax = figure.At(0, panel);
    ax.SetTitle(MethodTitle(method));
    for (std::size_t i = 0; i < data.series.size(); ++i) {
      const SweepSeries& s = data.series[i];
      const std::vector<double>& r = s.r2.at(method);
      const std::vector<double>& se = s.stderr_r2.at(method);
      std::vector<plot::Segment> bars;
      for (std::size_t k = 0; k < s.x.size(); ++k) {
        if (!(se[k] > 0) || !std::isfinite(r[k])) continue;
        bars.push_back({s.x[k], r[k] - 2 * se[k], s.x[k], r[k] + 2 * se[k]});
      }
      plot::Style style = plot::LineStyle(plot::Palette(static_cast<int>(i)), 2.0);
      style.marker = plot::Marker::kCircle;
      style.marker_size = 7;
      if (!bars.empty()) ax.Segments(bars, plot::LineStyle(style.color, 1.2));
      ax.Plot(s.x, r, style);
    }
    if (!data.categories.empty()) {
      std::vector<double> positions;
      for (std::size_t c = 0; c < data.categories.size(); ++c) positions.push_back(static_cast<double>(c));
      ax.SetXTickLabels(positions, data.categories);
      ax.SetXLimits(-0.5, data.categories.size() - 0.5);
    }
    ax.SetXLabel(data.parameter);
    ax.SetYLabel("residual variance R(2)");
    ax.HideLegend();
  }
  for (std::size_t i = 0; i < data.series.size(); ++i) {
    plot::Style style = plot::LineStyle(plot::Palette(static_cast<int>(i)), 2.0);
    style.marker = plot::Marker::kCircle;
    figure.AddSharedLegendEntry({data.series[i].label, style});
  }
  return figure.Render();
}

}  // namespace demoplan
