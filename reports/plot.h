#ifndef DEMOPLAN_REPORTS_PLOT_H_
#define DEMOPLAN_REPORTS_PLOT_H_

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace demoplan::plot {

// The report's figures as panels of data items, drawn by PLplot through its
// cairo devices: one code path writes a PNG and an SVG (vector, text as
// outlines of the system's sans font) of the same figure. PLplot draws the
// axes, ticks and legends; this layer lays out panels, keeps one style per
// series and makes the output reproducible byte for byte. Every size is in
// pixels of the PNG (points of the SVG).

struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
};

// A qualitative palette that tells up to 20 series apart (Tableau 10, then
// its light variants); repeats beyond that.
Color Palette(int i);
Color Mix(Color a, Color b, double t);  // a at t = 0, b at t = 1
inline constexpr Color kBlack{0, 0, 0};
inline constexpr Color kWhite{255, 255, 255};
inline constexpr Color kGrey{128, 128, 128};
inline constexpr Color kLightGrey{210, 210, 210};

enum class Marker { kNone, kCircle, kSquare, kTriangle, kDiamond, kCross, kPlus };
enum class Dash { kSolid, kDashed, kDotted };

struct Style {
  Color color;
  double line_width = 1.5;  // 0: no line
  Dash dash = Dash::kSolid;
  Marker marker = Marker::kNone;
  double marker_size = 7;  // diameter
  bool marker_filled = true;
  Color marker_edge = kBlack;  // outline of filled markers
  double marker_edge_width = 0;
  double alpha = 1.0;  // opacity of the whole series
};
Style LineStyle(Color color, double width = 1.5, Dash dash = Dash::kSolid);
Style MarkerStyle(Color color, Marker marker, double size = 7, bool filled = true);

enum class Align { kStart, kCentre, kEnd };
// kBelow: in the figure's shared legend below the panels, clear of the data.
enum class LegendPlace { kBest, kUpperLeft, kUpperRight, kLowerLeft, kLowerRight, kBelow };

struct Segment {
  double x0, y0, x1, y1;
};

// A legend line: a sample of the style (a line, a marker, or a filled patch)
// and its text.
struct LegendEntry {
  std::string label;
  Style style;
  bool patch = false;  // a filled square of style.color instead of a line
};

// One panel: data coordinates, the items drawn in them, and the decorations.
class PanelPainter;

class Axes {
 public:
  void SetTitle(std::string title) { title_ = std::move(title); }
  void SetXLabel(std::string label) { xlabel_ = std::move(label); }
  void SetYLabel(std::string label) { ylabel_ = std::move(label); }
  // Fixed limits; unset limits follow the data with a small margin.
  void SetXLimits(double lo, double hi);
  void SetYLimits(double lo, double hi);
  // One data unit is as long on both axes (embeddings, planning space).
  void SetEqualAspect(bool equal) { equal_aspect_ = equal; }
  // Ticks only at integers (dimensions).
  void SetIntegerXTicks(bool integer) { integer_x_ticks_ = integer; }
  void SetGrid(bool grid) { grid_ = grid; }
  // Categorical rows: y ticks only at `positions`, labelled by `labels`.
  void SetYTickLabels(std::vector<double> positions, std::vector<std::string> labels) {
    y_tick_positions_ = std::move(positions);
    y_tick_labels_ = std::move(labels);
  }
  // Categorical columns: x ticks only at `positions`, labelled by `labels`.
  void SetXTickLabels(std::vector<double> positions, std::vector<std::string> labels) {
    x_tick_positions_ = std::move(positions);
    x_tick_labels_ = std::move(labels);
  }
  // A panel of the grid left empty.
  void Hide() { hidden_ = true; }
  void SetLegend(LegendPlace place) { legend_place_ = place; }
  void SetLegendColumns(int columns) { legend_columns_ = columns; }
  void HideLegend() { legend_hidden_ = true; }

  // A polyline through the points with markers at them (per `style`).
  void Plot(const std::vector<double>& xs, const std::vector<double>& ys, const Style& style,
            const std::string& label = "");
  // Markers only.
  void Scatter(const std::vector<double>& xs, const std::vector<double>& ys, const Style& style,
               const std::string& label = "");
  void Segments(const std::vector<Segment>& segments, const Style& style,
                const std::string& label = "");
  // A filled polygon; `edge` draws its outline when edge.line_width > 0.
  void Polygon(const std::vector<double>& xs, const std::vector<double>& ys, Color fill,
               double alpha, const Style& edge, const std::string& label = "");
  // A horizontal band between y0 and y1 (either may be infinite) across the
  // whole panel.
  void HorizontalBand(double y0, double y1, Color fill, double alpha,
                      const std::string& label = "");
  // A grid of nx x ny cells over the data rectangle [x0, x1] x [y0, y1],
  // row 0 at the bottom (y0): cell (ix, iy) is painted palette[index[iy * nx
  // + ix]], or left empty where the index is negative. Drawn as one
  // rectangle per run of equal cells, so the SVG stays vector and small.
  void Cells(const std::vector<int>& index, int nx, int ny, const std::vector<Color>& palette,
             double x0, double x1, double y0, double y1, double alpha);
  // `halo`: a white outline keeps the text readable over lines and colours.
  void Text(double x, double y, const std::string& text, Color color, double height = 11,
            Align horizontal = Align::kCentre, Align vertical = Align::kCentre, bool halo = false);
  // An entry for the legend that no item provides (a raster's colours).
  void AddLegendEntry(LegendEntry entry) { extra_legend_.push_back(std::move(entry)); }

  struct Item;
  ~Axes();
  Axes();
  Axes(Axes&&) noexcept;
  Axes& operator=(Axes&&) noexcept;

 private:
  friend class Figure;
  friend class PanelPainter;
  std::string title_, xlabel_, ylabel_;
  double xlo_ = std::numeric_limits<double>::quiet_NaN(), xhi_ = xlo_, ylo_ = xlo_, yhi_ = xlo_;
  bool equal_aspect_ = false;
  bool integer_x_ticks_ = false;
  bool grid_ = true;
  bool hidden_ = false;
  std::vector<double> x_tick_positions_, y_tick_positions_;
  std::vector<std::string> x_tick_labels_;
  std::vector<std::string> y_tick_labels_;
  bool legend_hidden_ = false;
  int legend_columns_ = 1;
  LegendPlace legend_place_ = LegendPlace::kBest;
  std::vector<std::unique_ptr<Item>> items_;
  std::vector<LegendEntry> extra_legend_;
};

// A figure of rows x cols panels, an optional title, and an optional legend
// below the panels shared by all of them.
class Figure {
 public:
  Figure(int width, int height, int rows = 1, int cols = 1);
  Axes& At(int row, int col = 0);
  void SetTitle(std::string title) { title_ = std::move(title); }
  void AddSharedLegendEntry(LegendEntry entry) { shared_legend_.push_back(std::move(entry)); }

  // The figure at its final size as PNG and SVG. Rendering holds a lock:
  // PLplot keeps its current stream in global state.
  struct Rendered {
    int width = 0, height = 0;
    std::vector<std::uint8_t> png;
    std::string svg;
  };
  Rendered Render() const;

 private:
  int width_, height_, rows_, cols_;
  std::string title_;
  std::vector<Axes> axes_;
  std::vector<LegendEntry> shared_legend_;
  void Draw() const;  // into PLplot's current stream
};

using Rendered = Figure::Rendered;

// Tick positions in [lo, hi] at a "nice" step (1, 2 or 5 times a power of
// ten) giving about `target` ticks; and their labels, with as many decimals
// as the step needs.
std::vector<double> NiceTicks(double lo, double hi, int target, bool integer_only = false);
// The ticks an axis of `pixels` labels, about `spacing` pixels apart, and
// at least three where labels at half that spacing allow it.
std::vector<double> LabelledTicks(double lo, double hi, double pixels, double spacing,
                                  bool integer_only = false);
std::vector<std::string> TickLabels(const std::vector<double>& ticks);

// cairo numbers the groups of an SVG from a process-wide counter: renumber
// them in order of appearance so that the same figure gives the same bytes
// whatever was drawn before it.
std::string NormaliseSvgIds(const std::string& svg);
// The same drawing in fewer bytes: path coordinates to 0.01 px, and runs
// of consecutive opaque paths of one style joined into one path.
std::string CompactSvg(const std::string& svg);

}  // namespace demoplan::plot

#endif  // DEMOPLAN_REPORTS_PLOT_H_
