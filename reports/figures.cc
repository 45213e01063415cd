#include "reports/figures.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "common/format.h"

namespace demoplan {

using plot::Align;
using plot::Axes;
using plot::Color;
using plot::Dash;
using plot::Figure;
using plot::LegendEntry;
using plot::Marker;
using plot::Style;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> Column(const Eigen::MatrixX2d& m, int c) {
  return std::vector<double>(m.col(c).data(), m.col(c).data() + m.rows());
}

Style StartStyle(Color colour) {
  Style s = plot::MarkerStyle(colour, Marker::kCircle, 8);
  s.marker_edge_width = 1.0;
  return s;
}

Style EndStyle(Color colour) {
  Style s = plot::MarkerStyle(colour, Marker::kSquare, 8);
  s.marker_edge_width = 1.0;
  return s;
}

// Draws the sessions as lines with their start and end marked.
void DrawSessions(Axes& ax, const SessionPaths& sessions, double width, double alpha) {
  for (int s = 0; s < sessions.size(); ++s) {
    const Eigen::MatrixX2d& p = sessions.paths[s];
    if (p.rows() == 0) continue;
    Style line = plot::LineStyle(plot::Palette(s), width);
    line.alpha = alpha;
    ax.Plot(Column(p, 0), Column(p, 1), line);
  }
  for (int s = 0; s < sessions.size(); ++s) {
    const Eigen::MatrixX2d& p = sessions.paths[s];
    if (p.rows() == 0) continue;
    ax.Scatter({p(0, 0)}, {p(0, 1)}, StartStyle(plot::Palette(s)));
    ax.Scatter({p(p.rows() - 1, 0)}, {p(p.rows() - 1, 1)}, EndStyle(plot::Palette(s)));
  }
  ax.AddLegendEntry({"start", StartStyle(plot::kWhite)});
  ax.AddLegendEntry({"end", EndStyle(plot::kWhite)});
}

// Each plan its own colour and marker, over a white casing so that it
// stands out of the sessions' colours.
void DrawPlans(Axes& ax, const std::vector<PathInSpace>& plans) {
  for (std::size_t i = 0; i < plans.size(); ++i) {
    const Eigen::MatrixX2d& p = plans[i].points;
    if (p.rows() == 0) continue;
    const Style style = PlanStyle(static_cast<int>(i));
    ax.Plot(Column(p, 0), Column(p, 1), plot::LineStyle(plot::kWhite, style.line_width + 2.2));
    ax.Plot(Column(p, 0), Column(p, 1), plot::LineStyle(style.color, style.line_width, style.dash));
    // Markers about every 40th sample: long paths are subsampled.
    const Eigen::Index step = std::max<Eigen::Index>(1, p.rows() / 40);
    std::vector<double> xs, ys;
    for (Eigen::Index r = 0; r < p.rows(); r += step) {
      xs.push_back(p(r, 0));
      ys.push_back(p(r, 1));
    }
    Style markers = style;
    markers.line_width = 0;
    ax.Scatter(xs, ys, markers);
    ax.AddLegendEntry({plans[i].label, style});
  }
}

void AddSessionLegend(Figure& figure, const std::vector<std::string>& labels) {
  for (std::size_t s = 0; s < labels.size(); ++s) {
    figure.AddSharedLegendEntry({labels[s], plot::LineStyle(plot::Palette(static_cast<int>(s)), 2.5)});
  }
}

struct Box {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  void Add(const Eigen::MatrixX2d& p) {
    for (Eigen::Index r = 0; r < p.rows(); ++r) {
      if (!std::isfinite(p(r, 0)) || !std::isfinite(p(r, 1))) continue;
      x0 = std::min(x0, p(r, 0)), x1 = std::max(x1, p(r, 0));
      y0 = std::min(y0, p(r, 1)), y1 = std::max(y1, p(r, 1));
    }
  }
  double width() const { return x1 > x0 ? x1 - x0 : 1.0; }
  double height() const { return y1 > y0 ? y1 - y0 : 1.0; }
};

// The height of a one-panel figure `width` wide whose equal-aspect plot of
// `box` fills the panel, with room for a title and `legend_entries`
// entries of a shared legend below.
int HeightForAspect(int width, const Box& box, int legend_entries) {
  const double plot_width = width - 110.0;
  const double plot_height =
      std::clamp(plot_width * (box.height() * 1.1) / (box.width() * 1.08), 340.0, 820.0);
  const int legend_rows = (legend_entries * 250 + width - 41) / (width - 40);
  return static_cast<int>(plot_height + 33 + 10 + 55 + legend_rows * 19 + 12);
}

Box BoxOf(const SessionPaths& sessions) {
  Box box;
  for (const auto& p : sessions.paths) box.Add(p);
  return box;
}

// The light colours regions are painted in; the goal has its own.
Color RegionColour(int region) {
  static const Color kGoal{235, 105, 95};
  static const Color kColours[] = {{158, 202, 225}, {253, 205, 140}, {161, 217, 155},
                                   {203, 185, 222}, {240, 200, 175}, {247, 182, 210},
                                   {219, 219, 141}, {158, 218, 229}, {198, 219, 239},
                                   {253, 174, 107}, {199, 233, 192}, {218, 218, 235}};
  if (region == 0) return kGoal;
  return kColours[(region - 1) % static_cast<int>(std::size(kColours))];
}

}  // namespace

plot::Style PlanStyle(int i) {
  // Dark, saturated colours the sessions' palette does not use.
  static const Color kColours[] = {{20, 20, 20}, {190, 0, 120}, {0, 110, 110}, {120, 60, 0}, {70, 0, 160}};
  static const Marker kMarkers[] = {Marker::kSquare, Marker::kDiamond, Marker::kTriangle, Marker::kCircle};
  static const Dash kDashes[] = {Dash::kSolid, Dash::kDashed, Dash::kDotted};
  const int n = static_cast<int>(std::size(kColours));
  Style s = plot::LineStyle(kColours[((i % n) + n) % n], 1.8, kDashes[i % 3]);
  s.marker = kMarkers[i % 4];
  s.marker_size = 7;
  s.marker_edge = plot::kWhite;
  s.marker_edge_width = 0.8;
  return s;
}

std::string WaypointPolicyText(const std::string& policy) {
  if (policy == "centre") return "the exit boundary's centre";
  if (policy == "nearest") return "the nearest visible point of the exit boundary";
  if (policy == "compromise") {
    return "a compromise between the exit boundary's centre and its nearest visible point, nearer "
           "the centre where the boundary is narrow";
  }
  return policy;
}

plot::Style MethodStyle(const std::string& method) {
  Style s;
  s.line_width = 2.0;
  s.marker_size = 8;
  s.marker_edge_width = 0;
  if (method == "svd") {
    s.color = {31, 119, 180};
    s.marker = Marker::kCircle;
    s.dash = Dash::kDashed;
  } else if (method == "isomap") {
    s.color = {255, 127, 14};
    s.marker = Marker::kSquare;
    s.dash = Dash::kDotted;
  } else if (method == "stisomap") {
    s.color = {44, 160, 44};
    s.marker = Marker::kTriangle;
    s.marker_size = 9;
  } else {
    s.color = plot::kGrey;
    s.marker = Marker::kDiamond;
  }
  return s;
}

std::string MethodTitle(const std::string& method) {
  if (method == "svd") return "SVD";
  if (method == "isomap") return "Isomap";
  if (method == "stisomap") return "ST-Isomap";
  return method;
}

plot::Rendered ProjectionFigure(const ProjectionFigureData& data) {
  Box box = BoxOf(data.sessions);
  for (const auto& p : data.plans) box.Add(p.points);
  Figure figure(920, HeightForAspect(920, box, data.sessions.size()));
  figure.SetTitle(data.title);
  Axes& ax = figure.At(0);
  // Thin and light, under the demonstrations (the paper's red links).
  Style link = plot::LineStyle({215, 60, 60}, 0.5);
  link.alpha = 0.3;
  ax.Segments(data.links, link, "ST-Isomap correspondences");
  DrawSessions(ax, data.sessions, 2.0, 1.0);
  DrawPlans(ax, data.plans);
  ax.SetEqualAspect(true);
  ax.SetXLabel("SVD axis 1");
  ax.SetYLabel("SVD axis 2");
  AddSessionLegend(figure, data.sessions.labels);
  return figure.Render();
}

plot::Rendered EmbeddingsFigure(const std::vector<EmbeddingPanel>& panels,
                         const std::vector<std::string>& session_labels) {
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  Figure figure(std::max(560, 500 * n), 580, 1, n);
  figure.SetTitle("Two-dimensional embeddings of the demonstrations");
  for (int i = 0; i < static_cast<int>(panels.size()); ++i) {
    Axes& ax = figure.At(0, i);
    ax.SetTitle(panels[i].title);
    DrawSessions(ax, panels[i].sessions, 1.6, 1.0);
    ax.SetEqualAspect(true);
    ax.SetXLabel("coordinate 1");
    ax.SetYLabel("coordinate 2");
    if (i > 0) ax.HideLegend();
  }
  AddSessionLegend(figure, session_labels);
  return figure.Render();
}

plot::Rendered TriangulationFigure(const LiftMapData& lift, const SessionPaths& sessions,
                            const std::string& title) {
  Box box = BoxOf(sessions);
  box.Add(lift.vertex_coords);
  Figure figure(920, HeightForAspect(920, box, sessions.size()));
  figure.SetTitle(title);
  Axes& ax = figure.At(0);
  // Each edge once.
  std::set<std::pair<int, int>> edges;
  for (const auto& t : lift.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      edges.emplace(std::min(a, b), std::max(a, b));
    }
  }
  std::vector<plot::Segment> segments;
  segments.reserve(edges.size());
  for (const auto& [a, b] : edges) {
    segments.push_back({lift.vertex_coords(a, 0), lift.vertex_coords(a, 1), lift.vertex_coords(b, 0),
                        lift.vertex_coords(b, 1)});
  }
  ax.Segments(segments, plot::LineStyle({150, 150, 150}, 0.6),
              "Delaunay edges (" + std::to_string(lift.triangles.size()) + " triangles)");
  for (int s = 0; s < sessions.size(); ++s) {
    const Eigen::MatrixX2d& p = sessions.paths[s];
    ax.Plot(Column(p, 0), Column(p, 1), plot::LineStyle(plot::Palette(s), 1.2));
  }
  if (lift.vertices() > 0) {
    Style dot = plot::MarkerStyle({30, 30, 30}, Marker::kCircle, 2.2);
    ax.Scatter(std::vector<double>(lift.vertex_coords.col(0).data(),
                                   lift.vertex_coords.col(0).data() + lift.vertices()),
               std::vector<double>(lift.vertex_coords.col(1).data(),
                                   lift.vertex_coords.col(1).data() + lift.vertices()),
               dot, std::to_string(lift.vertices()) + " vertices");
  }
  ax.SetEqualAspect(true);
  ax.SetXLabel("planning coordinate 1");
  ax.SetYLabel("planning coordinate 2");
  AddSessionLegend(figure, sessions.labels);
  return figure.Render();
}

namespace {

constexpr Color kUnconnected{185, 185, 185};

// The region cells and the exit boundaries as two layers of cells.
bool PaintRegionCells(Axes& ax, const Regions& regions, const SafeSet* safeset) {
  const PlanningGrid& grid = regions.grid;
  std::vector<int> index(static_cast<std::size_t>(grid.cells()), -1);
  std::vector<Color> palette;
  const int unconnected = regions.count();
  for (int r = 0; r < regions.count(); ++r) palette.push_back(RegionColour(r));
  palette.push_back(kUnconnected);
  bool any_unconnected = false;
  for (int i = 0; i < grid.cells(); ++i) {
    const std::int32_t label = regions.labels[i];
    if (label >= 0 && label < regions.count()) {
      index[i] = label;
    } else if (label == Regions::kUnreachable || (safeset != nullptr && safeset->Safe(i))) {
      index[i] = unconnected;
      any_unconnected = true;
    }
  }
  const Eigen::Vector2d lo = grid.origin, hi = grid.upper();
  ax.Cells(index, grid.nx, grid.ny, palette, lo.x(), hi.x(), lo.y(), hi.y(), 1.0);
  std::vector<int> exits(static_cast<std::size_t>(grid.cells()), -1);
  for (std::int64_t c : regions.exit_cells) exits[static_cast<std::size_t>(c)] = 0;
  if (!regions.exit_cells.empty()) ax.Cells(exits, grid.nx, grid.ny, {{40, 40, 40}}, lo.x(), hi.x(), lo.y(), hi.y(), 0.6);
  return any_unconnected;
}

void DrawRegionOutlines(Axes& ax, const Regions& regions) {
  for (std::size_t k = 0; k + 1 < regions.ring_offsets.size(); ++k) {
    std::vector<double> xs, ys;
    for (std::int64_t v = regions.ring_offsets[k]; v < regions.ring_offsets[k + 1]; ++v) {
      xs.push_back(regions.ring_vertices(v, 0));
      ys.push_back(regions.ring_vertices(v, 1));
    }
    if (xs.empty()) continue;
    xs.push_back(xs.front());
    ys.push_back(ys.front());
    ax.Plot(xs, ys, plot::LineStyle({70, 70, 70}, 0.8));
  }
}

// The demonstrations, thin, under the plans: one polyline broken between
// sessions, drawn translucent once.
void DrawThinDemonstrations(Axes& ax, const SessionPaths& sessions) {
  std::vector<double> xs, ys;
  for (const Eigen::MatrixX2d& p : sessions.paths) {
    for (Eigen::Index r = 0; r < p.rows(); ++r) {
      xs.push_back(p(r, 0));
      ys.push_back(p(r, 1));
    }
    xs.push_back(kNaN);
    ys.push_back(kNaN);
  }
  Style line = plot::LineStyle({40, 40, 90}, 0.8);
  line.alpha = 0.55;
  if (!xs.empty()) ax.Plot(xs, ys, line, "demonstrations");
}

// Each cell's distance (in cells, chessboard) to the nearest cell outside
// its region: a number placed at a large distance sits well inside.
std::vector<int> InsideDepth(const Regions& regions) {
  const PlanningGrid& grid = regions.grid;
  std::vector<int> depth(static_cast<std::size_t>(grid.cells()), -1);
  std::vector<int> frontier;
  for (int iy = 0; iy < grid.ny; ++iy) {
    for (int ix = 0; ix < grid.nx; ++ix) {
      const int i = grid.Index(ix, iy), label = regions.labels[i];
      if (label < 0) continue;
      bool edge = ix == 0 || iy == 0 || ix == grid.nx - 1 || iy == grid.ny - 1;
      for (int d = 0; d < 4 && !edge; ++d) {
        const int jx = ix + (d == 0) - (d == 1), jy = iy + (d == 2) - (d == 3);
        edge = regions.labels[grid.Index(jx, jy)] != label;
      }
      if (edge) depth[i] = 0, frontier.push_back(i);
    }
  }
  for (int level = 1; !frontier.empty(); ++level) {
    std::vector<int> next;
    for (int i : frontier) {
      const int ix = grid.Column(i), iy = grid.Row(i);
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if (jx < 0 || jy < 0 || jx >= grid.nx || jy >= grid.ny) continue;
          const int j = grid.Index(jx, jy);
          if (depth[j] >= 0 || regions.labels[j] != regions.labels[i]) continue;
          depth[j] = level;
          next.push_back(j);
        }
      }
    }
    frontier = std::move(next);
  }
  return depth;
}

}  // namespace

std::vector<RegionNumber> PlaceRegionNumbers(const Regions& regions, double pixels_per_unit, int* left_out) {
  const PlanningGrid& grid = regions.grid;
  const std::vector<int> depth = InsideDepth(regions);
  std::vector<std::vector<int>> candidates(regions.count());
  for (int i = 0; i < grid.cells(); ++i) {
    if (regions.labels[i] >= 0 && regions.labels[i] < regions.count()) candidates[regions.labels[i]].push_back(i);
  }
  std::vector<RegionNumber> placed;
  *left_out = 0;
  for (int r = 0; r < regions.count(); ++r) {
    auto& cells = candidates[r];
    if (cells.empty()) continue;
    std::stable_sort(cells.begin(), cells.end(), [&](int a, int b) { return depth[a] > depth[b]; });
    RegionNumber number{r, r == 0 ? "goal" : std::to_string(r), {}, 0, 0};
    // 10 px text: about 6.5 px a character, with a margin.
    number.half_width = (3.3 * static_cast<double>(number.text.size()) + 3) / pixels_per_unit;
    number.half_height = 7.5 / pixels_per_unit;
    bool done = false;
    for (std::size_t k = 0; k < cells.size() && k < 400 && !done; ++k) {
      number.at = grid.Centre(cells[k]);
      done = std::none_of(placed.begin(), placed.end(), [&](const RegionNumber& o) {
        return std::abs(number.at.x() - o.at.x()) < number.half_width + o.half_width &&
               std::abs(number.at.y() - o.at.y()) < number.half_height + o.half_height;
      });
    }
    if (done) {
      placed.push_back(number);
    } else {
      ++*left_out;
    }
  }
  return placed;
}

plot::Rendered RegionsFigure(const RegionsFigureData& data, int* numbers_left_out) {
  const Regions& regions = *data.regions;
  const PlanningGrid& grid = regions.grid;
  Box box;
  Eigen::MatrixX2d corners(2, 2);
  corners << grid.origin.x(), grid.origin.y(), grid.upper().x(), grid.upper().y();
  box.Add(corners);
  const int width = 960, height = HeightForAspect(width, box, 9 + static_cast<int>(data.plans.size()));
  Figure figure(width, height);
  figure.SetTitle(data.title);
  Axes& ax = figure.At(0);
  const bool any_unconnected = PaintRegionCells(ax, regions, data.safeset);
  DrawRegionOutlines(ax, regions);
  DrawThinDemonstrations(ax, data.sessions);
  if (regions.goal_points.rows() > 0) {
    ax.Scatter(Column(regions.goal_points, 0), Column(regions.goal_points, 1),
               plot::MarkerStyle({110, 0, 0}, Marker::kCross, 7), "demonstration ends");
  }
  std::vector<double> wx, wy;
  for (int r = 1; r < regions.count() && r < regions.boundary_centre.rows(); ++r) {
    if (!std::isfinite(regions.boundary_centre(r, 0))) continue;
    wx.push_back(regions.boundary_centre(r, 0));
    wy.push_back(regions.boundary_centre(r, 1));
  }
  Style centre = plot::MarkerStyle(plot::kWhite, Marker::kCircle, 7);
  centre.marker_edge_width = 1.3;
  ax.Scatter(wx, wy, centre, "exit boundary centre; waypoint rule: " + regions.waypoint_policy);
  DrawPlans(ax, data.plans);
  // Pixels per data unit of the equal-aspect panel (plot::Figure's layout:
  // 88 px beside the plot area, 112 px above and below it, and the legend).
  const int legend_rows = (9 + static_cast<int>(data.plans.size()) + 2) / 3;
  const double pixels_per_unit =
      std::min((width - 88.0) / box.width(), (height - 112.0 - legend_rows * 19 - 16) / box.height());
  int left_out = 0;
  for (const RegionNumber& n : PlaceRegionNumbers(regions, pixels_per_unit, &left_out)) {
    ax.Text(n.at.x(), n.at.y(), n.text, {20, 20, 20}, 10, Align::kCentre, Align::kCentre, true);
  }
  if (numbers_left_out != nullptr) *numbers_left_out = left_out;
  ax.AddLegendEntry({"goal region", plot::LineStyle(RegionColour(0)), true});
  ax.AddLegendEntry({"regions (a colour each)", plot::LineStyle(RegionColour(1)), true});
  ax.AddLegendEntry({"exit boundary", plot::LineStyle({70, 70, 70}), true});
  if (any_unconnected) ax.AddLegendEntry({"safe, not connected to the goal", plot::LineStyle(kUnconnected), true});
  ax.SetXLimits(grid.origin.x(), grid.upper().x());
  ax.SetYLimits(grid.origin.y(), grid.upper().y());
  ax.SetEqualAspect(true);
  ax.SetGrid(false);
  ax.SetLegend(plot::LegendPlace::kBelow);
  ax.SetXLabel("planning coordinate 1");
  ax.SetYLabel("planning coordinate 2");
  return figure.Render();
}

plot::Rendered ResidualFigure(const Residuals& residuals) {
  struct Panel {
    std::string title;
    std::map<std::string, const ResidualCurve*> curves;
  };
  std::vector<Panel> panels;
  Panel all{"all demonstrations", {}};
  for (const auto& [m, res] : residuals.methods) all.curves[m] = &res.overall;
  panels.push_back(all);
  for (const auto& g : residuals.groups) {
    Panel p{g, {}};
    for (const auto& [m, res] : residuals.methods) {
      if (auto it = res.by_group.find(g); it != res.by_group.end()) p.curves[m] = &it->second;
    }
    panels.push_back(p);
  }
  double top = 0;
  for (const auto& p : panels) {
    for (const auto& [m, c] : p.curves) {
      for (double r : c->r) {
        if (std::isfinite(r)) top = std::max(top, r);
      }
    }
  }
  top = top > 0 ? top * 1.08 : 1.0;
  const int n = static_cast<int>(panels.size());
  Figure figure(std::max(520, 430 * n), 470, 1, n);
  figure.SetTitle("Residual variance against dimensionality");
  std::vector<std::string> methods_seen;
  bool any_error_bar = false;
  for (int i = 0; i < n; ++i) {
    Axes& ax = figure.At(0, i);
    ax.SetTitle(panels[i].title);
    std::vector<double> ex, ey;
    for (const std::string method : {"svd", "isomap", "stisomap"}) {
      auto it = panels[i].curves.find(method);
      if (it == panels[i].curves.end()) continue;
      const ResidualCurve& c = *it->second;
      std::vector<double> d, r;
      std::vector<plot::Segment> bars;
      for (std::size_t k = 0; k < c.r.size(); ++k) {
        d.push_back(static_cast<double>(k + 1));
        r.push_back(c.r[k]);
        const double se = k < c.standard_error.size() ? c.standard_error[k] : 0;
        if (se > 0) {
          // The bar and its caps: R(d) +- 2 standard errors (about 95 %).
          const double x = k + 1.0, lo = c.r[k] - 2 * se, hi = c.r[k] + 2 * se;
          bars.push_back({x, lo, x, hi});
          bars.push_back({x - 0.07, lo, x + 0.07, lo});
          bars.push_back({x - 0.07, hi, x + 0.07, hi});
          any_error_bar = true;
        }
      }
      const Style style = MethodStyle(method);
      if (!bars.empty()) ax.Segments(bars, plot::LineStyle(style.color, 1.2));
      ax.Plot(d, r, style);
      if (c.elbow >= 1 && c.elbow <= static_cast<int>(c.r.size())) {
        ex.push_back(c.elbow);
        ey.push_back(c.r[c.elbow - 1]);
      }
      if (std::find(methods_seen.begin(), methods_seen.end(), method) == methods_seen.end()) {
        methods_seen.push_back(method);
      }
    }
    Style elbow = plot::MarkerStyle(plot::kBlack, Marker::kCircle, 17, false);
    ax.Scatter(ex, ey, elbow);
    ax.SetIntegerXTicks(true);
    ax.SetXLimits(0.5, residuals.dmax + 0.5);
    ax.SetYLimits(0, top);
    ax.SetXLabel("dimensionality d");
    ax.SetYLabel("residual variance R(d)");
    ax.HideLegend();
  }
  for (const auto& m : methods_seen) figure.AddSharedLegendEntry({MethodTitle(m), MethodStyle(m)});
  figure.AddSharedLegendEntry({"elbow", plot::MarkerStyle(plot::kBlack, Marker::kCircle, 12, false)});
  if (any_error_bar) {
    figure.AddSharedLegendEntry({"±2 standard errors of R(d)", plot::LineStyle(plot::kGrey, 1.2)});
  }
  return figure.Render();
}

namespace {

// A plan's line over time: its colour and dash, no markers.
Style PlanLine(int i) {
  Style line = PlanStyle(i);
  line.marker = Marker::kNone;
  line.line_width = 2.2;
  return line;
}

// The lifted-plan figure's shared legend: each plan, the demonstrations
// they start from (or all, in colour), and the joint-limit band.
void AddLiftedPlanLegend(Figure& figure, const LiftedPlanFigureData& data, bool any_own) {
  for (std::size_t i = 0; i < data.plans.size(); ++i) {
    figure.AddSharedLegendEntry({data.plans[i].label, PlanLine(static_cast<int>(i))});
  }
  if (any_own) {
    for (std::size_t i = 0; i < data.plans.size() && i < data.own_demonstration.size(); ++i) {
      const int s = data.own_demonstration[i];
      if (s < 0 || s >= static_cast<int>(data.demonstrations.size())) continue;
      figure.AddSharedLegendEntry({"demonstration " + data.demonstrations[s].label,
                                   plot::LineStyle(plot::Palette(s), 2.0)});
    }
    figure.AddSharedLegendEntry({"other demonstrations", plot::LineStyle(plot::Mix(plot::kGrey, plot::kWhite, 0.55), 1.0)});
  } else {
    figure.AddSharedLegendEntry({"demonstrations (colour per session)", plot::LineStyle(plot::Palette(0), 1.0)});
  }
  Style band = plot::LineStyle({220, 50, 50});
  band.alpha = 0.18;
  figure.AddSharedLegendEntry({"beyond the joint limit", band, true});
}

// One joint's panel: the value range of the paths, widened to show a limit
// when it is near, and the limits themselves.
struct ChannelView {
  double lo = 0, hi = 1;              // the y range shown
  double t_end = 0;                   // the longest path's duration
  double lower = kNaN, upper = kNaN;  // the joint's limits (NaN: none)
};

ChannelView ChannelViewOf(const LiftedPlanFigureData& data, int c) {
  ChannelView view;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto extend = [&](const TimedPath& p) {
    if (p.q.cols() <= c) return;
    lo = std::min(lo, p.q.col(c).minCoeff());
    hi = std::max(hi, p.q.col(c).maxCoeff());
    if (p.time_s.size() > 0) view.t_end = std::max(view.t_end, p.time_s(p.time_s.size() - 1));
  };
  for (const auto& p : data.demonstrations) extend(p);
  for (const auto& p : data.plans) extend(p);
  if (!(hi >= lo)) lo = 0, hi = 1;
  const double span = std::max(hi - lo, 1e-6);
  view.lo = lo - 0.08 * span, view.hi = hi + 0.08 * span;
  view.lower = c < data.lower.size() ? data.lower(c) : kNaN;
  view.upper = c < data.upper.size() ? data.upper(c) : kNaN;
  if (std::isfinite(view.lower) && view.lower > lo - 0.6 * span) {
    view.lo = std::min(view.lo, view.lower - 0.1 * span);
  }
  if (std::isfinite(view.upper) && view.upper < hi + 0.6 * span) {
    view.hi = std::max(view.hi, view.upper + 0.1 * span);
  }
  return view;
}

void DrawJointLimits(Axes& ax, const ChannelView& view) {
  const Color limit_colour{220, 50, 50};
  if (std::isfinite(view.upper)) {
    ax.HorizontalBand(view.upper, std::numeric_limits<double>::infinity(), limit_colour, 0.18,
                      "beyond the joint limit");
  }
  if (std::isfinite(view.lower)) {
    ax.HorizontalBand(-std::numeric_limits<double>::infinity(), view.lower, limit_colour, 0.18,
                      "beyond the joint limit");
  }
}

void PlotChannel(Axes& ax, const TimedPath& p, int c, const Style& line) {
  ax.Plot(std::vector<double>(p.time_s.data(), p.time_s.data() + p.time_s.size()),
          std::vector<double>(p.q.col(c).data(), p.q.col(c).data() + p.q.rows()), line);
}

// The demonstrations (`own[s]`: a plan starts from demonstration s; the
// plans' own are drawn last, over the others), then the plans.
void DrawChannelPaths(Axes& ax, const LiftedPlanFigureData& data, int c, const std::vector<bool>& own,
                      bool any_own) {
  std::vector<std::size_t> order;
  for (std::size_t s = 0; s < data.demonstrations.size(); ++s) {
    if (!own[s]) order.push_back(s);
  }
  for (std::size_t s = 0; s < data.demonstrations.size(); ++s) {
    if (own[s]) order.push_back(s);
  }
  for (const std::size_t s : order) {
    const TimedPath& p = data.demonstrations[s];
    if (p.q.cols() <= c) continue;
    // Lightened rather than translucent: one opaque stroke per session.
    const Style line =
        !any_own ? plot::LineStyle(plot::Mix(plot::Palette(static_cast<int>(s)), plot::kWhite, 0.25), 1.0)
        : own[s] ? plot::LineStyle(plot::Palette(static_cast<int>(s)), 2.0)
                 : plot::LineStyle(plot::Mix(plot::kGrey, plot::kWhite, 0.55), 1.0);
    PlotChannel(ax, p, c, line);
  }
  for (std::size_t i = 0; i < data.plans.size(); ++i) {
    const TimedPath& p = data.plans[i];
    if (p.q.cols() <= c) continue;
    PlotChannel(ax, p, c, PlanLine(static_cast<int>(i)));
  }
}

// The panel's title (the joint, with its limits when it has both) and its
// y label (the unit, or the joint without one).
void LabelChannel(Axes& ax, const LiftedPlanFigureData& data, int c, const ChannelView& view) {
  std::string title = data.channel_names[c];
  const std::string unit = c < static_cast<int>(data.channel_units.size()) ? data.channel_units[c] : "";
  if (std::isfinite(view.lower) && std::isfinite(view.upper)) {
    title += "  (limits " + Fixed(view.lower, 2) + " .. " + Fixed(view.upper, 2) +
             (unit.empty() ? "" : " " + unit) + ")";
  }
  ax.SetTitle(title);
  ax.SetYLabel(unit.empty() ? data.channel_names[c] : unit);
}

}  // namespace

plot::Rendered LiftedPlanFigure(const LiftedPlanFigureData& data) {
  const int channels = static_cast<int>(data.channel_names.size());
  std::vector<bool> own(data.demonstrations.size(), false);
  bool any_own = false;
  for (std::size_t s = 0; s < data.demonstrations.size(); ++s) {
    own[s] = std::find(data.own_demonstration.begin(), data.own_demonstration.end(),
                       static_cast<int>(s)) != data.own_demonstration.end();
    any_own = any_own || own[s];
  }
  const int cols = channels > 3 ? 2 : 1;
  const int rows = std::max(1, (channels + cols - 1) / cols);
  Figure figure(cols == 2 ? 1100 : 720, 60 + 235 * rows, rows, cols);
  figure.SetTitle(data.title);
  for (int c = 0; c < channels; ++c) {
    Axes& ax = figure.At(c / cols, c % cols);
    const ChannelView view = ChannelViewOf(data, c);
    DrawJointLimits(ax, view);
    DrawChannelPaths(ax, data, c, own, any_own);
    ax.SetYLimits(view.lo, view.hi);
    ax.SetXLimits(0, view.t_end > 0 ? view.t_end : 1);
    LabelChannel(ax, data, c, view);
    if (c / cols == rows - 1 || c + cols >= channels) ax.SetXLabel("time from start (s)");
    ax.HideLegend();
  }
  for (int c = channels; c < rows * cols; ++c) figure.At(c / cols, c % cols).Hide();
  AddLiftedPlanLegend(figure, data, any_own);
  return figure.Render();
}

plot::Rendered AssessmentFigure(const std::vector<DemonstratorCurve>& demonstrators) {
  Figure figure(1100, 480, 1, 2);
  figure.SetTitle("Skill assessment: each demonstrator's sessions embedded alone (ST-Isomap)");
  std::vector<std::string> labels;
  for (const auto& d : demonstrators) {
    if (std::find(labels.begin(), labels.end(), d.label) == labels.end()) labels.push_back(d.label);
  }
  std::sort(labels.begin(), labels.end());
  auto label_colour = [&](const std::string& label) {
    if (label.empty()) return plot::kGrey;
    const auto at = std::find(labels.begin(), labels.end(), label) - labels.begin();
    return plot::Palette(static_cast<int>(at));
  };
  const Marker markers[] = {Marker::kCircle, Marker::kSquare, Marker::kTriangle, Marker::kDiamond,
                            Marker::kCross, Marker::kPlus};
  Axes& curves = figure.At(0, 0);
  int dmax = 1;
  for (std::size_t i = 0; i < demonstrators.size(); ++i) {
    const auto& d = demonstrators[i];
    std::vector<double> xs;
    for (std::size_t k = 0; k < d.residual.size(); ++k) xs.push_back(k + 1.0);
    dmax = std::max<int>(dmax, static_cast<int>(d.residual.size()));
    Style s = plot::LineStyle(label_colour(d.label), 1.6);
    s.marker = markers[i % std::size(markers)];
    s.marker_size = 7;
    curves.Plot(xs, d.residual, s, d.demonstrator + (d.label.empty() ? "" : " (" + d.label + ")"));
  }
  curves.SetTitle("own residual variance");
  curves.SetIntegerXTicks(true);
  curves.SetXLimits(0.5, dmax + 0.5);
  curves.SetXLabel("dimensionality d");
  curves.SetYLabel("residual variance R(d)");
  curves.SetLegend(plot::LegendPlace::kBest);

  Axes& bars = figure.At(0, 1);
  std::vector<std::size_t> order(demonstrators.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return demonstrators[a].score < demonstrators[b].score; });
  double lo = 0, hi = 0;
  for (const auto& d : demonstrators) lo = std::min(lo, d.score), hi = std::max(hi, d.score);
  const double span = std::max(hi - lo, 1e-6);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto& d = demonstrators[order[k]];
    const double y = static_cast<double>(k);
    const Color c = label_colour(d.label);
    bars.Polygon({0, d.score, d.score, 0}, {y - 0.35, y - 0.35, y + 0.35, y + 0.35}, c, 0.85,
                 plot::LineStyle(plot::Mix(c, plot::kBlack, 0.4), 0.8),
                 d.label.empty() ? "no label" : d.label);
  }
  std::vector<double> rows;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < order.size(); ++k) {
    rows.push_back(static_cast<double>(k));
    names.push_back(demonstrators[order[k]].demonstrator);
  }
  bars.SetYTickLabels(rows, names);
  bars.SetXLimits(std::min(0.0, lo - 0.05 * span), hi + 0.08 * span);
  bars.SetYLimits(-0.8, std::max<double>(1, order.size()) - 0.2);
  bars.SetTitle("skill score (higher = more skilled)");
  bars.SetXLabel("score");

  bars.SetLegend(plot::LegendPlace::kLowerRight);
  return figure.Render();
}

plot::Rendered AssessmentFeaturesFigure(const AssessmentFeaturesData& data) {
  const int panels = std::max<int>(1, static_cast<int>(data.panels.size()));
  // At most four panels a row, the rows as full as they can be.
  const int rows = (panels + 3) / 4;
  const int cols = (panels + rows - 1) / rows;
  Figure figure(300 * cols + 100, 240 * rows + 160, rows, cols);
  figure.SetTitle("Skill features of each demonstrator against their level");
  // Rows: the levels in order, else every label (sorted), unlabelled last.
  std::vector<std::string> row_names = data.levels;
  if (row_names.empty()) {
    for (const auto& l : data.labels) {
      if (std::find(row_names.begin(), row_names.end(), l) == row_names.end()) row_names.push_back(l);
    }
    std::sort(row_names.begin(), row_names.end(), [](const std::string& a, const std::string& b) {
      return a.empty() != b.empty() ? !a.empty() : a < b;
    });
  }
  auto row_of = [&](const std::string& label) {
    const auto it = std::find(row_names.begin(), row_names.end(), label);
    return it == row_names.end() ? -1 : static_cast<int>(it - row_names.begin());
  };
  std::vector<std::string> shown_names;
  for (const auto& r : row_names) shown_names.push_back(r.empty() ? "no label" : r);
  std::vector<double> positions;
  for (std::size_t r = 0; r < row_names.size(); ++r) positions.push_back(static_cast<double>(r));
  for (int p = 0; p < rows * cols; ++p) {
    Axes& ax = figure.At(p / cols, p % cols);
    if (p >= static_cast<int>(data.panels.size())) {
      ax.Hide();
      continue;
    }
    const FeaturePanel& panel = data.panels[p];
    // Per row, the demonstrators spread a little apart so that equal values
    // stay visible.
    std::vector<int> seen(row_names.size(), 0), total(row_names.size(), 0);
    for (const auto& l : data.labels) {
      if (row_of(l) >= 0) ++total[row_of(l)];
    }
    for (std::size_t r = 0; r < row_names.size(); ++r) {
      std::vector<double> xs, ys;
      for (std::size_t d = 0; d < data.labels.size() && d < panel.values.size(); ++d) {
        if (row_of(data.labels[d]) != static_cast<int>(r) || !std::isfinite(panel.values[d])) continue;
        const double offset = total[r] > 1 ? 0.5 * (seen[r]++ / (total[r] - 1.0) - 0.5) : 0.0;
        xs.push_back(panel.values[d]);
        ys.push_back(static_cast<double>(r) + offset);
      }
      const Color c = row_names[r].empty() ? plot::kGrey : plot::Palette(static_cast<int>(r));
      Style s = plot::MarkerStyle(c, Marker::kCircle, 8);
      s.marker_edge = plot::Mix(c, plot::kBlack, 0.4);
      s.marker_edge_width = 0.8;
      s.alpha = 0.85;
      if (!xs.empty()) ax.Scatter(xs, ys, s);
    }
    ax.SetYTickLabels(positions, shown_names);
    ax.SetYLimits(-0.6, std::max<double>(1, row_names.size()) - 0.4);
    ax.SetTitle(panel.title);
    ax.HideLegend();
  }
  return figure.Render();
}

}  // namespace demoplan
