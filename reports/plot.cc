#include "reports/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <mutex>
#include <regex>
#include <stdexcept>

#include <plplot.h>

namespace demoplan::plot {

namespace {

bool Finite(double v) { return std::isfinite(v); }

// Font sizes (character height, px).
constexpr double kTickText = 10.5;
constexpr double kLabelText = 11.5;
constexpr double kTitleText = 12.5;
constexpr double kFigureTitleText = 14;
constexpr double kLegendText = 10.5;

// PLplot's cairo devices map 72 dots to the inch; character heights are
// given in millimetres.
double Mm(double px) { return px * 25.4 / 72.0; }
void TextHeight(double px) { plschr(Mm(px), 1.0); }

// '#' starts an escape sequence in PLplot's text.
std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

// Colour-map 0 slots: 0 the background, 1 the colour being drawn with, 2
// black, 3 grey, from 4 the legend's entries.
constexpr int kDrawSlot = 1, kBlackSlot = 2, kGreySlot = 3, kFirstLegendSlot = 4, kSlots = 160;

void UseColour(Color c, double alpha = 1.0) {
  plscol0a(kDrawSlot, c.r, c.g, c.b, std::clamp(alpha, 0.0, 1.0));
  plcol0(kDrawSlot);
}

// PLplot's line styles: 1 solid, 2 short dashes, 3 long dashes.
int LineStyleCode(Dash dash) { return dash == Dash::kDashed ? 3 : dash == Dash::kDotted ? 2 : 1; }

}  // namespace

// --- colours and styles ---------------------------------------------------

Color Palette(int i) {
  static const Color kColors[] = {
      {31, 119, 180},  {255, 127, 14},  {44, 160, 44},   {214, 39, 40},   {148, 103, 189},
      {140, 86, 75},   {227, 119, 194}, {127, 127, 127}, {188, 189, 34},  {23, 190, 207},
      {174, 199, 232}, {255, 187, 120}, {152, 223, 138}, {255, 152, 150}, {197, 176, 213},
      {196, 156, 148}, {247, 182, 210}, {199, 199, 199}, {219, 219, 141}, {158, 218, 229}};
  const int n = static_cast<int>(std::size(kColors));
  return kColors[((i % n) + n) % n];
}

Color Mix(Color a, Color b, double t) {
  auto m = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround(x + (y - x) * std::clamp(t, 0.0, 1.0)));
  };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b)};
}

Style LineStyle(Color color, double width, Dash dash) {
  Style s;
  s.color = color;
  s.line_width = width;
  s.dash = dash;
  return s;
}

Style MarkerStyle(Color color, Marker marker, double size, bool filled) {
  Style s;
  s.color = color;
  s.line_width = 0;
  s.marker = marker;
  s.marker_size = size;
  s.marker_filled = filled;
  return s;
}

// --- ticks ----------------------------------------------------------------

std::vector<double> NiceTicks(double lo, double hi, int target, bool integer_only) {
  if (!(hi > lo) || !Finite(lo) || !Finite(hi)) return {lo};
  target = std::max(2, target);
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  double step = (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * magnitude;
  if (integer_only) step = std::max(1.0, std::round(step));
  std::vector<double> ticks;
  const double eps = step * 1e-9;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1) {
    const double v = k * step;
    ticks.push_back(std::abs(v) < eps ? 0.0 : v);
  }
  return ticks;
}

std::vector<double> LabelledTicks(double lo, double hi, double pixels, double spacing,
                                  bool integer_only) {
  // A range that hugs its data can hold a single multiple of the nice step
  // (0.8 of 0.68 .. 0.99), and one label gives no scale: finer steps are
  // tried, down to labels half the spacing apart, until three fall inside.
  const int target = std::max(2, static_cast<int>(pixels / spacing));
  std::vector<double> ticks = NiceTicks(lo, hi, target, integer_only);
  for (int finer = target + 1; ticks.size() < 3 && finer <= 200; ++finer) {
    std::vector<double> more = NiceTicks(lo, hi, finer, integer_only);
    if (more.size() < 2) continue;
    if ((more[1] - more[0]) / (hi - lo) * pixels < spacing / 2) break;
    if (more.size() > ticks.size()) ticks = std::move(more);
  }
  return ticks;
}

std::vector<std::string> TickLabels(const std::vector<double>& ticks) {
  std::vector<std::string> labels;
  if (ticks.empty()) return labels;
  double step = 0, largest = 0;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    largest = std::max(largest, std::abs(ticks[i]));
    if (i > 0) step = ticks[i] - ticks[i - 1];
  }
  const bool scientific = largest >= 1e5 || (step > 0 && step < 1e-4);
  const int decimals =
      step > 0 ? std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9))) : 2;
  char buffer[64];
  for (double v : ticks) {
    if (scientific) {
      std::snprintf(buffer, sizeof buffer, "%.3g", v);
    } else {
      std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
    }
    labels.push_back(buffer);
  }
  return labels;
}

// --- axes -----------------------------------------------------------------

struct Axes::Item {
  enum class Kind { kPolyline, kScatter, kSegments, kPolygon, kBand, kCells, kText } kind;
  std::vector<double> xs, ys;
  std::vector<Segment> segments;
  Style style;
  Color fill;
  double alpha = 1;
  std::vector<int> cells;
  int nx = 0, ny = 0;
  std::vector<Color> palette;
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  std::string text;
  double text_height = 11;
  Align horizontal = Align::kCentre, vertical = Align::kCentre;
  bool halo = false;
  std::string label;
};

Axes::Axes() = default;
Axes::~Axes() = default;
Axes::Axes(Axes&&) noexcept = default;
Axes& Axes::operator=(Axes&&) noexcept = default;

void Axes::SetXLimits(double lo, double hi) {
  xlo_ = lo;
  xhi_ = hi;
}

void Axes::SetYLimits(double lo, double hi) {
  ylo_ = lo;
  yhi_ = hi;
}

void Axes::Plot(const std::vector<double>& xs, const std::vector<double>& ys, const Style& style,
                const std::string& label) {
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kPolyline;
  item->xs = xs;
  item->ys = ys;
  item->style = style;
  item->label = label;
  items_.push_back(std::move(item));
}

void Axes::Scatter(const std::vector<double>& xs, const std::vector<double>& ys, const Style& style,
                   const std::string& label) {
  Plot(xs, ys, style, label);
  items_.back()->kind = Item::Kind::kScatter;
}

void Axes::Segments(const std::vector<Segment>& segments, const Style& style,
                    const std::string& label) {
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kSegments;
  item->segments = segments;
  item->style = style;
  item->label = label;
  items_.push_back(std::move(item));
}

void Axes::Polygon(const std::vector<double>& xs, const std::vector<double>& ys, Color fill,
                   double alpha, const Style& edge, const std::string& label) {
  Plot(xs, ys, edge, label);
  items_.back()->kind = Item::Kind::kPolygon;
  items_.back()->fill = fill;
  items_.back()->alpha = alpha;
}

void Axes::HorizontalBand(double y0, double y1, Color fill, double alpha, const std::string& label) {
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kBand;
  item->y0 = y0;
  item->y1 = y1;
  item->fill = fill;
  item->alpha = alpha;
  item->style.line_width = 0;
  item->label = label;
  items_.push_back(std::move(item));
}

void Axes::Cells(const std::vector<int>& index, int nx, int ny, const std::vector<Color>& palette,
                 double x0, double x1, double y0, double y1, double alpha) {
  if (nx <= 0 || ny <= 0 || static_cast<std::size_t>(nx) * ny != index.size()) {
    throw std::invalid_argument("plot::Axes::Cells: index holds " + std::to_string(index.size()) +
                                " cells, not " + std::to_string(nx) + " x " + std::to_string(ny));
  }
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kCells;
  item->cells = index;
  item->nx = nx;
  item->ny = ny;
  item->palette = palette;
  item->x0 = x0, item->x1 = x1, item->y0 = y0, item->y1 = y1;
  item->alpha = alpha;
  items_.push_back(std::move(item));
}

void Axes::Text(double x, double y, const std::string& text, Color color, double height,
                Align horizontal, Align vertical, bool halo) {
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kText;
  item->xs = {x};
  item->ys = {y};
  item->text = text;
  item->style.color = color;
  item->text_height = height;
  item->horizontal = horizontal;
  item->vertical = vertical;
  item->halo = halo;
  items_.push_back(std::move(item));
}

// --- rendering ------------------------------------------------------------

namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!Finite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Empty() const { return !(hi >= lo); }
};

// The data range padded by a margin; a degenerate range gets a width.
void Pad(Range& r, double fraction) {
  if (r.Empty()) {
    r.lo = 0;
    r.hi = 1;
    return;
  }
  double span = r.hi - r.lo;
  if (span <= 0) {
    span = std::max(std::abs(r.lo) * 0.2, 1e-9) * 5;
    r.lo -= span / 2;
    r.hi += span / 2;
    return;
  }
  r.lo -= span * fraction;
  r.hi += span * fraction;
}

// A rectangle in pixels of the figure, y down from the top.
struct PixelBox {
  double x = 0, y = 0, width = 0, height = 0;
};

// Sets PLplot's viewport to `box` of a `width` x `height` figure.
void Viewport(const PixelBox& box, int width, int height) {
  plvpor(box.x / width, (box.x + box.width) / width, 1.0 - (box.y + box.height) / height,
         1.0 - box.y / height);
}

// Tick labels with as many decimals as the step needs, thousands grouped.
struct TickSteps {
  double x = 0, y = 0;
};

void FormatTick(PLINT axis, PLFLT value, char* label, PLINT length, PLPointer data) {
  const auto* steps = static_cast<const TickSteps*>(data);
  const double step = axis == PL_X_AXIS ? steps->x : steps->y;
  if (std::abs(value) < std::abs(step) * 1e-9) value = 0;
  std::string text = TickLabels({value, value + (step > 0 ? step : 1)}).front();
  if (!text.empty() && text[0] == '-') text = "\u2212" + text.substr(1);  // a true minus sign
  std::snprintf(label, static_cast<std::size_t>(length), "%s", text.c_str());
}

std::vector<std::vector<std::pair<double, double>>> SplitAtGaps(const std::vector<double>& xs,
                                                                const std::vector<double>& ys) {
  std::vector<std::vector<std::pair<double, double>>> pieces(1);
  for (std::size_t i = 0; i < xs.size() && i < ys.size(); ++i) {
    if (Finite(xs[i]) && Finite(ys[i])) {
      pieces.back().push_back({xs[i], ys[i]});
    } else if (!pieces.back().empty()) {
      pieces.emplace_back();
    }
  }
  return pieces;
}

void Polyline(const std::vector<std::pair<double, double>>& points) {
  if (points.size() < 2) return;
  std::vector<PLFLT> x, y;
  for (const auto& [px, py] : points) x.push_back(px), y.push_back(py);
  plline(static_cast<PLINT>(x.size()), x.data(), y.data());
}

void Fill(const std::vector<double>& xs, const std::vector<double>& ys) {
  if (xs.size() < 3) return;
  plfill(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
}

void SetStroke(const Style& style) {
  plwidth(style.line_width);
  pllsty(LineStyleCode(style.dash));
}

// A marker's outline around (0, 0), radius 1, in pixel directions (y up).
std::vector<std::pair<double, double>> MarkerShape(Marker marker, double radius_px) {
  std::vector<std::pair<double, double>> shape;
  const double pi = std::acos(-1.0);
  auto ring = [&](int corners, double phase, double scale) {
    for (int k = 0; k < corners; ++k) {
      const double a = phase + 2 * pi * k / corners;
      shape.push_back({scale * std::cos(a), scale * std::sin(a)});
    }
  };
  switch (marker) {
    case Marker::kCircle: ring(radius_px < 3 ? 8 : 20, 0, 1); break;
    case Marker::kSquare: ring(4, pi / 4, 0.92 * std::sqrt(2.0)); break;
    case Marker::kTriangle: ring(3, pi / 2, 1.15); break;
    case Marker::kDiamond: ring(4, 0, 1.2); break;
    default: break;
  }
  for (auto& [x, y] : shape) x *= radius_px, y *= radius_px;
  return shape;
}

}  // namespace

// Draws one panel: limits, grid, items, frame, titles and its legend.
class PanelPainter {
 public:
  PanelPainter(const Axes& axes, PixelBox plot_area, int width, int height)
      : axes_(axes), area_(plot_area), width_(width), height_(height) {}

  void Paint() {
    FindLimits();
    Viewport(area_, width_, height_);
    plwind(xlo_, xhi_, ylo_, yhi_);
    Frame(/*grid=*/true);
    for (const auto& item : axes_.items_) Item(*item);
    pllsty(1);
    Frame(/*grid=*/false);
    Titles();
    if (!axes_.legend_hidden_) Legend();
  }

  static std::vector<LegendEntry> LegendEntries(const Axes& axes);
  // A legend of `entries` placed by `position` (PL_POSITION_*) inside the
  // current viewport; `columns` > 1 lays it out in rows.
  static void DrawLegend(const std::vector<LegendEntry>& entries, int position, int columns,
                         double sample_fraction, bool box);

 private:
  void FindLimits();
  void Frame(bool grid);
  void Titles();
  void Legend();
  void Item(const Axes::Item& item);
  void Markers(const Axes::Item& item);
  void CellsItem(const Axes::Item& item);
  void TextItem(const Axes::Item& item);
  double XPerPixel() const { return (xhi_ - xlo_) / area_.width; }
  double YPerPixel() const { return (yhi_ - ylo_) / area_.height; }

  const Axes& axes_;
  PixelBox area_;
  int width_, height_;
  double xlo_ = 0, xhi_ = 1, ylo_ = 0, yhi_ = 1;
  TickSteps steps_;
};

void PanelPainter::FindLimits() {
  Range x, y;
  for (const auto& item : axes_.items_) {
    for (std::size_t i = 0; i < item->xs.size() && item->kind != Axes::Item::Kind::kText; ++i) {
      if (Finite(item->xs[i]) && Finite(item->ys[i])) x.Add(item->xs[i]), y.Add(item->ys[i]);
    }
    for (const auto& s : item->segments) x.Add(s.x0), x.Add(s.x1), y.Add(s.y0), y.Add(s.y1);
    if (item->kind == Axes::Item::Kind::kCells) x.Add(item->x0), x.Add(item->x1), y.Add(item->y0), y.Add(item->y1);
  }
  Pad(x, 0.04);
  Pad(y, 0.05);
  xlo_ = Finite(axes_.xlo_) ? axes_.xlo_ : x.lo;
  xhi_ = Finite(axes_.xhi_) ? axes_.xhi_ : x.hi;
  ylo_ = Finite(axes_.ylo_) ? axes_.ylo_ : y.lo;
  yhi_ = Finite(axes_.yhi_) ? axes_.yhi_ : y.hi;
  if (axes_.equal_aspect_) {
    // Widen the range that has more pixels per unit.
    const double per_x = area_.width / (xhi_ - xlo_), per_y = area_.height / (yhi_ - ylo_);
    if (per_x > per_y) {
      const double half = area_.width / per_y / 2, mid = (xlo_ + xhi_) / 2;
      xlo_ = mid - half, xhi_ = mid + half;
    } else {
      const double half = area_.height / per_x / 2, mid = (ylo_ + yhi_) / 2;
      ylo_ = mid - half, yhi_ = mid + half;
    }
  }
  auto step = [](double lo, double hi, double pixels, double spacing, bool integer) {
    const auto ticks = LabelledTicks(lo, hi, pixels, spacing, integer);
    return ticks.size() >= 2 ? ticks[1] - ticks[0] : hi - lo;
  };
  // Dimensions (integer ticks) are few and short: tick every one that fits.
  steps_.x = step(xlo_, xhi_, area_.width, axes_.integer_x_ticks_ ? 30 : 95, axes_.integer_x_ticks_);
  steps_.y = step(ylo_, yhi_, area_.height, 55, false);
}

void PanelPainter::Frame(bool grid) {
  const bool categorical = !axes_.y_tick_positions_.empty();
  if (grid) {
    if (!axes_.grid_) return;
    UseColour({225, 225, 225});
    plwidth(0.7);
    plbox(axes_.x_tick_positions_.empty() ? "g" : "", steps_.x, 0, categorical ? "" : "g", steps_.y, 0);
    return;
  }
  plcol0(kBlackSlot);
  plwidth(0.9);
  TextHeight(kTickText);
  plslabelfunc(FormatTick, &steps_);
  const int x_minor = axes_.integer_x_ticks_ ? 1 : 0;
  const bool x_categorical = !axes_.x_tick_positions_.empty();
  plbox(x_categorical ? "bc" : "bcnsto", steps_.x, x_minor, categorical ? "bc" : "bcnstvo", steps_.y, 0);
  plslabelfunc(nullptr, nullptr);
  for (std::size_t i = 0; i < axes_.x_tick_positions_.size() && i < axes_.x_tick_labels_.size(); ++i) {
    const double at = (axes_.x_tick_positions_[i] - xlo_) / (xhi_ - xlo_);
    if (at >= 0 && at <= 1) plmtex("b", 1.4, at, 0.5, Escape(axes_.x_tick_labels_[i]).c_str());
  }
  for (std::size_t i = 0; i < axes_.y_tick_positions_.size() && i < axes_.y_tick_labels_.size(); ++i) {
    const double at = (axes_.y_tick_positions_[i] - ylo_) / (yhi_ - ylo_);
    if (at < 0 || at > 1) continue;
    plmtex("lv", 0.7, at, 1.0, Escape(axes_.y_tick_labels_[i]).c_str());
  }
}

void PanelPainter::Titles() {
  plcol0(kBlackSlot);
  TextHeight(kLabelText);
  if (!axes_.xlabel_.empty()) plmtex("b", 2.9, 0.5, 0.5, Escape(axes_.xlabel_).c_str());
  const double ylabel_at = axes_.y_tick_positions_.empty() ? 4.6 : 9.0;
  if (!axes_.ylabel_.empty()) plmtex("l", ylabel_at, 0.5, 0.5, Escape(axes_.ylabel_).c_str());
  TextHeight(kTitleText);
  if (!axes_.title_.empty()) plmtex("t", 0.9, 0.5, 0.5, Escape(axes_.title_).c_str());
}

void PanelPainter::Item(const Axes::Item& item) {
  using Kind = Axes::Item::Kind;
  const Style& style = item.style;
  switch (item.kind) {
    case Kind::kPolyline:
      if (style.line_width > 0) {
        UseColour(style.color, style.alpha);
        SetStroke(style);
        for (const auto& piece : SplitAtGaps(item.xs, item.ys)) Polyline(piece);
        pllsty(1);
      }
      Markers(item);
      break;
    case Kind::kScatter: Markers(item); break;
    case Kind::kSegments:
      UseColour(style.color, style.alpha);
      SetStroke(style);
      for (const auto& s : item.segments) pljoin(s.x0, s.y0, s.x1, s.y1);
      pllsty(1);
      break;
    case Kind::kPolygon: {
      UseColour(item.fill, item.alpha);
      Fill(item.xs, item.ys);
      if (style.line_width > 0 && item.xs.size() >= 2) {
        UseColour(style.color, style.alpha);
        SetStroke(style);
        auto ring = SplitAtGaps(item.xs, item.ys).front();
        if (!ring.empty()) ring.push_back(ring.front());
        Polyline(ring);
      }
      break;
    }
    case Kind::kBand: {
      const double y0 = std::max(item.y0, ylo_), y1 = std::min(item.y1, yhi_);
      if (y1 <= y0) break;
      UseColour(item.fill, item.alpha);
      Fill({xlo_, xhi_, xhi_, xlo_}, {y0, y0, y1, y1});
      break;
    }
    case Kind::kCells: CellsItem(item); break;
    case Kind::kText: TextItem(item); break;
  }
}

void PanelPainter::Markers(const Axes::Item& item) {
  const Style& style = item.style;
  if (style.marker == Marker::kNone) return;
  const double r = style.marker_size / 2, sx = XPerPixel(), sy = YPerPixel();
  const auto shape = MarkerShape(style.marker, r);
  for (std::size_t i = 0; i < item.xs.size() && i < item.ys.size(); ++i) {
    const double x = item.xs[i], y = item.ys[i];
    if (!Finite(x) || !Finite(y)) continue;
    if (shape.empty()) {  // a cross or a plus: two strokes
      UseColour(style.color, style.alpha);
      plwidth(1.4);
      if (style.marker == Marker::kCross) {
        const double a = 0.75 * r;
        pljoin(x - a * sx, y - a * sy, x + a * sx, y + a * sy);
        pljoin(x - a * sx, y + a * sy, x + a * sx, y - a * sy);
      } else {
        pljoin(x - r * sx, y, x + r * sx, y);
        pljoin(x, y - r * sy, x, y + r * sy);
      }
      continue;
    }
    std::vector<double> xs, ys;
    for (const auto& [dx, dy] : shape) xs.push_back(x + dx * sx), ys.push_back(y + dy * sy);
    if (style.marker_filled) {
      UseColour(style.color, style.alpha);
      Fill(xs, ys);
    }
    const bool edge = !style.marker_filled || style.marker_edge_width > 0;
    if (!edge) continue;
    UseColour(style.marker_filled ? style.marker_edge : style.color, style.alpha);
    plwidth(style.marker_filled ? style.marker_edge_width : 1.4);
    xs.push_back(xs.front());
    ys.push_back(ys.front());
    plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
  }
}

void PanelPainter::CellsItem(const Axes::Item& item) {
  const double cw = (item.x1 - item.x0) / item.nx, ch = (item.y1 - item.y0) / item.ny;
  // Opaque runs overlap their neighbours by a fraction of a pixel, which
  // hides the anti-aliasing seam between adjacent rectangles.
  const double ox = item.alpha >= 1 ? 0.4 * XPerPixel() : 0, oy = item.alpha >= 1 ? 0.4 * YPerPixel() : 0;
  std::map<int, std::vector<std::array<double, 4>>> runs;  // colour -> x0, x1, y0, y1
  for (int iy = 0; iy < item.ny; ++iy) {
    for (int ix = 0; ix < item.nx;) {
      const int colour = item.cells[static_cast<std::size_t>(iy) * item.nx + ix];
      int end = ix + 1;
      while (end < item.nx && item.cells[static_cast<std::size_t>(iy) * item.nx + end] == colour) ++end;
      if (colour >= 0 && colour < static_cast<int>(item.palette.size())) {
        runs[colour].push_back({item.x0 + ix * cw, item.x0 + end * cw + ox, item.y0 + iy * ch,
                                item.y0 + (iy + 1) * ch + oy});
      }
      ix = end;
    }
  }
  for (const auto& [colour, rects] : runs) {
    UseColour(item.palette[colour], item.alpha);
    for (const auto& r : rects) Fill({r[0], r[1], r[1], r[0]}, {r[2], r[2], r[3], r[3]});
  }
}

void PanelPainter::TextItem(const Axes::Item& item) {
  if (item.text.empty()) return;
  const double just = item.horizontal == Align::kStart ? 0 : item.horizontal == Align::kEnd ? 1 : 0.5;
  // PLplot's reference point is half a capital's height above the
  // baseline; shift it for the other vertical alignments.
  const double shift = item.vertical == Align::kStart ? -0.5 : item.vertical == Align::kEnd ? 0.5 : 0;
  const double x = item.xs[0], y = item.ys[0] + shift * item.text_height * YPerPixel();
  if (item.halo) {
    const double w = 0.62 * item.text_height * static_cast<double>(item.text.size()) + 4, h = item.text_height * 1.5;
    const double left = x - just * w * XPerPixel();
    UseColour(kWhite, 0.8);
    Fill({left, left + w * XPerPixel(), left + w * XPerPixel(), left},
         {y - h / 2 * YPerPixel(), y - h / 2 * YPerPixel(), y + h / 2 * YPerPixel(), y + h / 2 * YPerPixel()});
  }
  UseColour(item.style.color);
  TextHeight(item.text_height);
  plptex(x, y, 1, 0, just, Escape(item.text).c_str());
}

std::vector<LegendEntry> PanelPainter::LegendEntries(const Axes& axes) {
  std::vector<LegendEntry> entries;
  auto seen = [&entries](const std::string& label) {
    return std::any_of(entries.begin(), entries.end(), [&](const LegendEntry& e) { return e.label == label; });
  };
  for (const auto& item : axes.items_) {
    if (item->label.empty() || seen(item->label)) continue;
    LegendEntry entry{item->label, item->style};
    if (item->kind == Axes::Item::Kind::kPolygon || item->kind == Axes::Item::Kind::kBand) {
      entry.patch = true;
      entry.style.color = item->fill;
      entry.style.alpha = item->alpha;
    }
    if (item->kind == Axes::Item::Kind::kScatter) entry.style.line_width = 0;
    entries.push_back(entry);
  }
  for (const auto& e : axes.extra_legend_) {
    if (!seen(e.label)) entries.push_back(e);
  }
  return entries;
}

namespace {

// The glyph PLplot's legend draws for a marker (DejaVu Sans has them all).
const char* MarkerGlyph(Marker marker, bool filled) {
  switch (marker) {
    case Marker::kCircle: return filled ? "\u25CF" : "\u25CB";
    case Marker::kSquare: return filled ? "\u25A0" : "\u25A1";
    case Marker::kTriangle: return filled ? "\u25B2" : "\u25B3";
    case Marker::kDiamond: return filled ? "\u25C6" : "\u25C7";
    case Marker::kCross: return "\u2715";
    case Marker::kPlus: return "+";
    case Marker::kNone: return "";
  }
  return "";
}

}  // namespace

void PanelPainter::DrawLegend(const std::vector<LegendEntry>& given, int position, int columns,
                              double sample_fraction, bool box) {
  const std::size_t n = std::min<std::size_t>(given.size(), kSlots - kFirstLegendSlot);
  if (n == 0) return;
  std::vector<PLINT> opt(n), colour(n), text_colour(n, kBlackSlot), patterns(n, 0), styles(n, 1), numbers(n, 1);
  std::vector<PLFLT> box_scale(n, 0.8), box_width(n, 0.5), widths(n, 1), symbol_scale(n, 1);
  std::vector<std::string> texts(n), symbols(n);
  for (std::size_t i = 0; i < n; ++i) {
    const LegendEntry& e = given[i];
    const int slot = kFirstLegendSlot + static_cast<int>(i);
    colour[i] = slot;
    // Faint series (thin translucent links) get a legend sample one can see.
    plscol0a(slot, e.style.color.r, e.style.color.g, e.style.color.b, std::clamp(e.style.alpha, e.patch ? 0.15 : 0.7, 1.0));
    texts[i] = Escape(e.label);
    if (e.patch) {
      opt[i] = PL_LEGEND_COLOR_BOX;
      continue;
    }
    opt[i] = 0;
    if (e.style.line_width > 0) {
      opt[i] |= PL_LEGEND_LINE;
      widths[i] = std::max(e.style.line_width, 1.0);
      styles[i] = LineStyleCode(e.style.dash);
    }
    if (e.style.marker != Marker::kNone) {
      opt[i] |= PL_LEGEND_SYMBOL;
      symbols[i] = MarkerGlyph(e.style.marker, e.style.marker_filled);
      symbol_scale[i] = std::clamp(e.style.marker_size / 9.0, 0.5, 1.6);
      // A filled marker with an edge in a light colour (white) reads as its edge.
      if (e.style.marker_filled && e.style.color.r > 240 && e.style.color.g > 240 && e.style.color.b > 240) {
        symbols[i] = MarkerGlyph(e.style.marker, false);
        plscol0a(slot, e.style.marker_edge.r, e.style.marker_edge.g, e.style.marker_edge.b, 1.0);
      }
    }
    if (opt[i] == 0) opt[i] = PL_LEGEND_NONE;
  }
  std::vector<const char*> text_ptr, symbol_ptr;
  for (std::size_t i = 0; i < n; ++i) text_ptr.push_back(texts[i].c_str()), symbol_ptr.push_back(symbols[i].c_str());
  const int cols = std::clamp(columns, 1, static_cast<int>(n));
  const int rows = (static_cast<int>(n) + cols - 1) / cols;
  plscol0a(kGreySlot, 170, 170, 170, 1.0);
  PLFLT legend_width = 0, legend_height = 0;
  TextHeight(kLegendText);
  pllegend(&legend_width, &legend_height,
           PL_LEGEND_BACKGROUND | (box ? PL_LEGEND_BOUNDING_BOX : 0) | (cols > 1 ? PL_LEGEND_ROW_MAJOR : 0),
           position, 0.015, 0.015, sample_fraction, 0, kGreySlot, 1, rows, cols, static_cast<PLINT>(n),
           opt.data(), 0.8, 1.0, 1.9, 0.0, text_colour.data(), text_ptr.data(), colour.data(), patterns.data(),
           box_scale.data(), box_width.data(), colour.data(), styles.data(), widths.data(), colour.data(),
           symbol_scale.data(), numbers.data(), symbol_ptr.data());
}

void PanelPainter::Legend() {
  const std::vector<LegendEntry> entries = LegendEntries(axes_);
  if (entries.empty()) return;
  int corner = PL_POSITION_TOP | PL_POSITION_RIGHT;
  switch (axes_.legend_place_) {
    case LegendPlace::kUpperLeft: corner = PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case LegendPlace::kLowerLeft: corner = PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    case LegendPlace::kLowerRight: corner = PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
    case LegendPlace::kUpperRight: break;
    case LegendPlace::kBelow: return;  // drawn by the figure
    case LegendPlace::kBest: {
      // The corner quarter of the panel with the fewest data points.
      int counts[4] = {0, 0, 0, 0};
      const int corners[4] = {PL_POSITION_TOP | PL_POSITION_RIGHT, PL_POSITION_TOP | PL_POSITION_LEFT,
                              PL_POSITION_BOTTOM | PL_POSITION_RIGHT, PL_POSITION_BOTTOM | PL_POSITION_LEFT};
      for (const auto& item : axes_.items_) {
        for (std::size_t i = 0; i < item->xs.size() && i < item->ys.size(); ++i) {
          const double u = (item->xs[i] - xlo_) / (xhi_ - xlo_), v = (item->ys[i] - ylo_) / (yhi_ - ylo_);
          if (!(u >= 0 && u <= 1 && v >= 0 && v <= 1)) continue;
          if (u > 0.55 && v > 0.55) ++counts[0];
          if (u < 0.45 && v > 0.55) ++counts[1];
          if (u > 0.55 && v < 0.45) ++counts[2];
          if (u < 0.45 && v < 0.45) ++counts[3];
        }
      }
      corner = corners[std::min_element(counts, counts + 4) - counts];
      break;
    }
  }
  const int position = PL_POSITION_INSIDE | PL_POSITION_VIEWPORT | corner;
  DrawLegend(entries, position, axes_.legend_columns_, 32.0 / area_.width, true);
}

// --- figures --------------------------------------------------------------

Figure::Figure(int width, int height, int rows, int cols)
    : width_(width), height_(height), rows_(std::max(1, rows)), cols_(std::max(1, cols)) {
  axes_.resize(static_cast<std::size_t>(rows_) * cols_);
}

Axes& Figure::At(int row, int col) {
  if (row < 0 || row >= rows_ || col < 0 || col >= cols_) {
    throw std::out_of_range("plot::Figure::At(" + std::to_string(row) + ", " + std::to_string(col) + ")");
  }
  return axes_[static_cast<std::size_t>(row) * cols_ + col];
}

namespace {

constexpr double kTitleBand = 34, kLegendRow = 19, kLegendColumn = 250;
constexpr double kPanelLeft = 72, kPanelRight = 16, kPanelTop = 30, kPanelBottom = 48;

// As many columns as the longest entry leaves room for (about 7 px a
// character of legend text, and the sample beside it).
int LegendColumns(int width, const std::vector<LegendEntry>& entries) {
  std::size_t longest = 0;
  for (const auto& e : entries) longest = std::max(longest, e.label.size());
  const double column = std::max(kLegendColumn / 2, 7.2 * static_cast<double>(longest) + 100);
  return std::clamp(static_cast<int>((width - 30) / column), 1, std::max<int>(1, static_cast<int>(entries.size())));
}

}  // namespace

void Figure::Draw() const {
  pladv(0);
  const double top = title_.empty() ? 6 : kTitleBand;
  std::vector<LegendEntry> below = shared_legend_;
  for (const Axes& ax : axes_) {
    if (ax.hidden_ || ax.legend_hidden_ || ax.legend_place_ != LegendPlace::kBelow) continue;
    for (const LegendEntry& e : PanelPainter::LegendEntries(ax)) below.push_back(e);
  }
  const int legend_cols = LegendColumns(width_, below);
  const int legend_rows = below.empty() ? 0 : (static_cast<int>(below.size()) + legend_cols - 1) / legend_cols;
  const double legend_band = legend_rows > 0 ? legend_rows * kLegendRow + 16 : 0;
  const double cell_w = static_cast<double>(width_) / cols_;
  const double cell_h = (height_ - top - legend_band) / rows_;
  if (!title_.empty()) {
    Viewport({0, 0, static_cast<double>(width_), kTitleBand}, width_, height_);
    plcol0(kBlackSlot);
    TextHeight(kFigureTitleText);
    plmtex("t", -1.9, 0.5, 0.5, Escape(title_).c_str());
  }
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const Axes& ax = axes_[static_cast<std::size_t>(r) * cols_ + c];
      if (ax.hidden_) continue;
      const double left = ax.y_tick_positions_.empty() ? kPanelLeft : kPanelLeft + 50;
      const PixelBox plot{c * cell_w + left, top + r * cell_h + kPanelTop, cell_w - left - kPanelRight,
                          cell_h - kPanelTop - kPanelBottom};
      if (plot.width < 20 || plot.height < 20) continue;
      PanelPainter(ax, plot, width_, height_).Paint();
    }
  }
  if (legend_rows > 0) {
    Viewport({10, height_ - legend_band, width_ - 20.0, legend_band - 6}, width_, height_);
    PanelPainter::DrawLegend(below, PL_POSITION_INSIDE | PL_POSITION_VIEWPORT | PL_POSITION_TOP,
                             legend_cols, 32.0 / (width_ - 20.0), false);
  }
}

std::string NormaliseSvgIds(const std::string& svg) {
  static const std::regex kSurface("surface[0-9]+");
  std::map<std::string, std::string> renamed;
  std::string out;
  auto begin = std::sregex_iterator(svg.begin(), svg.end(), kSurface);
  std::size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    const std::string id = it->str();
    const auto at = renamed.emplace(id, "surface" + std::to_string(renamed.size() + 1)).first;
    out.append(svg, last, static_cast<std::size_t>(it->position()) - last);
    out += at->second;
    last = static_cast<std::size_t>(it->position() + it->length());
  }
  out.append(svg, last, std::string::npos);
  return out;
}

namespace {

// Path data to 0.01 px: cairo writes six decimals, four more than any
// screen or printer resolves.
std::string RoundPathData(const std::string& d) {
  std::string out;
  out.reserve(d.size());
  for (std::size_t i = 0; i < d.size();) {
    const char c = d[i];
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.')) {
      out += c;
      ++i;
      continue;
    }
    char* end = nullptr;
    const double v = std::strtod(d.c_str() + i, &end);
    if (end == d.c_str() + i) {
      out += c;
      ++i;
      continue;
    }
    char text[48];
    std::snprintf(text, sizeof text, "%.2f", v);
    std::string number = text;
    number.erase(number.find_last_not_of('0') + 1);
    if (number.back() == '.') number.pop_back();
    if (number == "-0") number = "0";
    out += number;
    i = static_cast<std::size_t>(end - d.c_str());
  }
  return out;
}

struct SvgPath {
  std::string style, d, transform;
};

// `<path style=".." d=".."[ transform=".."]/>` exactly, as cairo writes it.
// (By hand: std::regex recurses per character, and a path's data runs to
// megabytes.)
bool ParsePath(const std::string& element, SvgPath* path) {
  std::size_t at = 0;
  auto quoted = [&](const char* before, std::string* value) {
    const std::size_t n = std::strlen(before);
    if (element.compare(at, n, before) != 0) return false;
    const std::size_t close = element.find('"', at + n);
    if (close == std::string::npos) return false;
    *value = element.substr(at + n, close - at - n);
    at = close + 1;
    return true;
  };
  path->transform.clear();
  if (!quoted("<path style=\"", &path->style) || !quoted(" d=\"", &path->d)) return false;
  if (element.compare(at, 2, "/>") == 0) return at + 2 == element.size();
  return quoted(" transform=\"", &path->transform) && element.compare(at, 2, "/>") == 0 &&
         at + 2 == element.size();
}

std::string PathElement(const SvgPath& p) {
  return "<path style=\"" + p.style + "\" d=\"" + p.d + "\"" +
         (p.transform.empty() ? "" : " transform=\"" + p.transform + "\"") + "/>";
}

// Drawn in one path or in several, an opaque style paints the same pixels;
// a translucent one would paint the overlaps of its pieces once, not twice.
bool Opaque(const std::string& style) {
  for (std::size_t at = style.find("opacity:"); at != std::string::npos;
       at = style.find("opacity:", at + 1)) {
    const std::size_t value = at + 8;
    if (style.compare(value, 1, "1") != 0 ||
        (value + 1 < style.size() && style[value + 1] != ';')) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::string CompactSvg(const std::string& svg) {
  std::string out;
  out.reserve(svg.size() / 2);
  std::optional<SvgPath> pending;
  auto flush = [&] {
    if (pending) out += PathElement(*pending);
    pending.reset();
  };
  std::size_t i = 0;
  while (i < svg.size()) {
    const std::size_t start = svg.find("<path ", i);
    if (start == std::string::npos) break;
    const std::size_t end = svg.find("/>", start);
    if (end == std::string::npos) break;
    const std::string between = svg.substr(i, start - i);
    const std::string element = svg.substr(start, end + 2 - start);
    SvgPath path;
    const bool parsed = ParsePath(element, &path);
    const bool blank = between.find_first_not_of(" \n") == std::string::npos;
    if (parsed) path.d = RoundPathData(path.d);
    if (parsed && pending && blank && Opaque(path.style) && path.style == pending->style &&
        path.transform == pending->transform) {
      pending->d += " " + path.d;  // consecutive: the drawing order is kept
    } else {
      flush();
      out += between;
      if (parsed && Opaque(path.style)) {
        pending = std::move(path);
      } else {
        out += parsed ? PathElement(path) : element;
      }
    }
    i = end + 2;
  }
  flush();
  out.append(svg, i, std::string::npos);
  return out;
}

namespace {

// PLplot keeps the current stream in global state.
std::mutex& PlplotMutex() {
  static std::mutex mutex;
  return mutex;
}

}  // namespace

Figure::Rendered Figure::Render() const {
  std::lock_guard<std::mutex> lock(PlplotMutex());
  Rendered out;
  out.width = width_;
  out.height = height_;
  for (const char* device : {"pngcairo", "svgcairo"}) {
    char* buffer = nullptr;
    std::size_t length = 0;
    FILE* stream = open_memstream(&buffer, &length);
    if (stream == nullptr) throw std::runtime_error("plot: cannot open a memory stream");
    PLINT id = 0;
    plmkstrm(&id);
    plsdev(device);
    plsfile(stream);  // closed by plend1
    plspage(0, 0, width_, height_, 0, 0);
    plscolbg(255, 255, 255);
    plscmap0n(kSlots);
    plinit();
    plscol0a(kBlackSlot, 0, 0, 0, 1.0);
    plscol0a(kGreySlot, 128, 128, 128, 1.0);
    Draw();
    plend1();
    const std::string bytes(buffer, length);
    std::free(buffer);
    if (device[0] == 'p') {
      out.png.assign(bytes.begin(), bytes.end());
    } else {
      out.svg = CompactSvg(NormaliseSvgIds(bytes));
    }
  }
  return out;
}

}  // namespace demoplan::plot
