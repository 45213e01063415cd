#include "reports/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace demoplan::plot {

namespace {

constexpr int S = kSupersample;
constexpr int kShift = 3;  // fixed-point bits of OpenCV's sub-pixel drawing
constexpr double kOne = 1 << kShift;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Font sizes (cap height, px at 100 %).
constexpr double kTickText = 11;
constexpr double kLabelText = 12;
constexpr double kTitleText = 13;
constexpr double kFigureTitleText = 15;
constexpr double kLegendText = 11;

cv::Scalar Bgr(Color c) { return cv::Scalar(c.b, c.g, c.r); }

cv::Point Fixed(cv::Point2d p) {
  return cv::Point(static_cast<int>(std::lround(p.x * kOne)),
                   static_cast<int>(std::lround(p.y * kOne)));
}

int Thickness(double width_px) { return std::max(1, static_cast<int>(std::lround(width_px * S))); }

bool Finite(double v) { return std::isfinite(v); }

// --- text -----------------------------------------------------------------

double FontScale(double cap_height_px) {
  static const double cap_at_one = [] {
    int baseline = 0;
    return static_cast<double>(cv::getTextSize("H", kFont, 1.0, 1, &baseline).height);
  }();
  return cap_height_px * S / cap_at_one;
}

int TextThickness(double cap_height_px, bool bold) {
  const double t = cap_height_px * S / (bold ? 8.0 : 11.0);
  return std::max(1, static_cast<int>(std::lround(t)));
}

struct TextBox {
  int width = 0, height = 0, baseline = 0;
};

TextBox MeasureText(const std::string& text, double height, bool bold = false) {
  TextBox box;
  const cv::Size size =
      cv::getTextSize(text, kFont, FontScale(height), TextThickness(height, bold), &box.baseline);
  box.width = size.width;
  box.height = size.height;
  return box;
}

// Draws `text` so that its box is aligned to `anchor` (supersampled pixels).
void DrawText(cv::Mat& image, const std::string& text, cv::Point2d anchor, double height,
              Color color, Align horizontal, Align vertical, bool bold = false, bool halo = false) {
  if (text.empty()) return;
  const TextBox box = MeasureText(text, height, bold);
  double x = anchor.x, y = anchor.y;
  if (horizontal == Align::kCentre) x -= box.width / 2.0;
  if (horizontal == Align::kEnd) x -= box.width;
  // y is the baseline; the box spans [y - height, y].
  if (vertical == Align::kStart) y += box.height;
  if (vertical == Align::kCentre) y += box.height / 2.0;
  const cv::Point origin(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  if (halo) {
    cv::putText(image, text, origin, kFont, FontScale(height), cv::Scalar(255, 255, 255),
                TextThickness(height, bold) + 3 * S, cv::LINE_AA);
  }
  cv::putText(image, text, origin, kFont, FontScale(height), Bgr(color), TextThickness(height, bold),
              cv::LINE_AA);
}

// Text turned 90 degrees counter-clockwise, centred on `centre`.
void DrawVerticalText(cv::Mat& image, const std::string& text, cv::Point2d centre, double height,
                      Color color) {
  if (text.empty()) return;
  const TextBox box = MeasureText(text, height);
  const int pad = 2 * S;
  cv::Mat mask(box.height + box.baseline + 2 * pad, box.width + 2 * pad, CV_8UC1, cv::Scalar(0));
  cv::putText(mask, text, cv::Point(pad, pad + box.height), kFont, FontScale(height),
              cv::Scalar(255), TextThickness(height, false), cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(mask, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x0 = static_cast<int>(std::lround(centre.x - turned.cols / 2.0));
  const int y0 = static_cast<int>(std::lround(centre.y - turned.rows / 2.0));
  for (int r = 0; r < turned.rows; ++r) {
    const int y = y0 + r;
    if (y < 0 || y >= image.rows) continue;
    for (int c = 0; c < turned.cols; ++c) {
      const int x = x0 + c;
      if (x < 0 || x >= image.cols) continue;
      const double a = turned.at<std::uint8_t>(r, c) / 255.0;
      if (a == 0) continue;
      cv::Vec3b& px = image.at<cv::Vec3b>(y, x);
      px[0] = static_cast<std::uint8_t>(px[0] * (1 - a) + color.b * a);
      px[1] = static_cast<std::uint8_t>(px[1] * (1 - a) + color.g * a);
      px[2] = static_cast<std::uint8_t>(px[2] * (1 - a) + color.r * a);
    }
  }
}

// --- strokes and markers --------------------------------------------------

// The visible pieces of a polyline for a dash pattern (lengths in
// supersampled px).
std::vector<std::vector<cv::Point2d>> DashPieces(const std::vector<cv::Point2d>& points, Dash dash,
                                                 double width) {
  if (dash == Dash::kSolid || points.size() < 2) return {points};
  const double w = std::max(1.0, width) * S;
  const double on = dash == Dash::kDashed ? 4.0 * w + 3 * S : 0.01;
  const double off = dash == Dash::kDashed ? 2.5 * w + 2 * S : 2.2 * w + S;
  std::vector<std::vector<cv::Point2d>> pieces;
  bool drawing = true;
  double left = on;
  std::vector<cv::Point2d> current{points[0]};
  for (std::size_t i = 1; i < points.size(); ++i) {
    cv::Point2d a = points[i - 1];
    const cv::Point2d b = points[i];
    double length = std::hypot(b.x - a.x, b.y - a.y);
    while (length > left) {
      const double t = left / length;
      const cv::Point2d cut = a + (b - a) * t;
      if (drawing) {
        current.push_back(cut);
        pieces.push_back(current);
        current.clear();
      } else {
        current = {cut};
      }
      drawing = !drawing;
      length -= left;
      a = cut;
      left = drawing ? on : off;
    }
    left -= length;
    if (drawing) current.push_back(b);
  }
  if (drawing && current.size() >= 2) pieces.push_back(current);
  return pieces;
}

void StrokePolyline(cv::Mat& image, const std::vector<cv::Point2d>& points, const Style& style) {
  if (style.line_width <= 0 || points.size() < 2) return;
  const int thickness = Thickness(style.line_width);
  for (const auto& piece : DashPieces(points, style.dash, style.line_width)) {
    if (piece.size() < 2) continue;
    std::vector<cv::Point> fixed;
    fixed.reserve(piece.size());
    for (const auto& p : piece) fixed.push_back(Fixed(p));
    cv::polylines(image, fixed, false, Bgr(style.color), thickness, cv::LINE_AA, kShift);
  }
}

std::vector<cv::Point2d> MarkerOutline(Marker marker, cv::Point2d c, double r) {
  switch (marker) {
    case Marker::kSquare: {
      const double h = r * 0.88;
      return {{c.x - h, c.y - h}, {c.x + h, c.y - h}, {c.x + h, c.y + h}, {c.x - h, c.y + h}};
    }
    case Marker::kTriangle:
      return {{c.x, c.y - 1.15 * r}, {c.x + r, c.y + 0.75 * r}, {c.x - r, c.y + 0.75 * r}};
    case Marker::kDiamond:
      return {{c.x, c.y - 1.2 * r}, {c.x + 0.9 * r, c.y}, {c.x, c.y + 1.2 * r}, {c.x - 0.9 * r, c.y}};
    default:
      return {};
  }
}

void DrawMarker(cv::Mat& image, cv::Point2d c, const Style& style) {
  const double r = style.marker_size * S / 2.0;
  const cv::Scalar colour = Bgr(style.color);
  const int edge = style.marker_edge_width > 0 ? Thickness(style.marker_edge_width) : 0;
  switch (style.marker) {
    case Marker::kNone:
      return;
    case Marker::kCircle: {
      const int radius = static_cast<int>(std::lround(r * kOne));
      if (style.marker_filled) {
        cv::circle(image, Fixed(c), radius, colour, cv::FILLED, cv::LINE_AA, kShift);
        if (edge > 0) {
          cv::circle(image, Fixed(c), radius, Bgr(style.marker_edge), edge, cv::LINE_AA, kShift);
        }
      } else {
        cv::circle(image, Fixed(c), radius, colour, Thickness(1.3), cv::LINE_AA, kShift);
      }
      return;
    }
    case Marker::kCross:
    case Marker::kPlus: {
      const double h = style.marker == Marker::kCross ? r * 0.8 : r;
      const int t = Thickness(std::max(1.3, style.marker_size / 5.0));
      if (style.marker == Marker::kCross) {
        cv::line(image, Fixed({c.x - h, c.y - h}), Fixed({c.x + h, c.y + h}), colour, t, cv::LINE_AA, kShift);
        cv::line(image, Fixed({c.x - h, c.y + h}), Fixed({c.x + h, c.y - h}), colour, t, cv::LINE_AA, kShift);
      } else {
        cv::line(image, Fixed({c.x - h, c.y}), Fixed({c.x + h, c.y}), colour, t, cv::LINE_AA, kShift);
        cv::line(image, Fixed({c.x, c.y - h}), Fixed({c.x, c.y + h}), colour, t, cv::LINE_AA, kShift);
      }
      return;
    }
    default: {
      std::vector<cv::Point> fixed;
      for (const auto& p : MarkerOutline(style.marker, c, r)) fixed.push_back(Fixed(p));
      if (style.marker_filled) {
        cv::fillConvexPoly(image, fixed, colour, cv::LINE_AA, kShift);
        if (edge > 0) cv::polylines(image, fixed, true, Bgr(style.marker_edge), edge, cv::LINE_AA, kShift);
      } else {
        cv::polylines(image, fixed, true, colour, Thickness(1.3), cv::LINE_AA, kShift);
      }
    }
  }
}

// Draws with `draw` at the given opacity: the part of `image` inside `bounds`
// (where `draw` paints) is kept and blended back.
template <class Draw>
void WithAlpha(cv::Mat& image, double alpha, cv::Rect bounds, Draw draw) {
  if (alpha >= 1.0) {
    draw(image);
    return;
  }
  bounds &= cv::Rect(0, 0, image.cols, image.rows);
  if (bounds.empty()) return;
  const cv::Mat before = image(bounds).clone();
  draw(image);
  cv::Mat after = image(bounds);
  cv::addWeighted(after, alpha, before, 1.0 - alpha, 0.0, after);
}

template <class Draw>
void WithAlpha(cv::Mat& image, double alpha, Draw draw) {
  WithAlpha(image, alpha, cv::Rect(0, 0, image.cols, image.rows), draw);
}

// The pixels a set of points with lines and markers of `style` may touch.
cv::Rect Footprint(const std::vector<cv::Point2d>& points, const Style& style) {
  if (points.empty()) return {};
  double x0 = points[0].x, x1 = x0, y0 = points[0].y, y1 = y0;
  for (const auto& p : points) {
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const double pad = (style.line_width + style.marker_size + style.marker_edge_width + 2) * S;
  return cv::Rect(cv::Point(static_cast<int>(std::floor(x0 - pad)), static_cast<int>(std::floor(y0 - pad))),
                  cv::Point(static_cast<int>(std::ceil(x1 + pad)), static_cast<int>(std::ceil(y1 + pad))));
}

// --- legends --------------------------------------------------------------

constexpr double kLegendSample = 26;  // px of the line sample
constexpr double kLegendRow = kLegendText + 8;
constexpr double kLegendPad = 6;

struct LegendLayout {
  int columns = 1, rows = 0;
  std::vector<double> column_widths;  // supersampled px
  cv::Size size;
};

LegendLayout MeasureLegend(const std::vector<LegendEntry>& entries, int columns) {
  LegendLayout layout;
  layout.columns = std::max(1, std::min<int>(columns, entries.size()));
  layout.rows = (static_cast<int>(entries.size()) + layout.columns - 1) / layout.columns;
  layout.column_widths.assign(layout.columns, 0);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int col = static_cast<int>(i) / layout.rows;
    const double w = (kLegendSample + 6) * S + MeasureText(entries[i].label, kLegendText).width;
    layout.column_widths[col] = std::max(layout.column_widths[col], w);
  }
  double width = 2 * kLegendPad * S;
  for (double w : layout.column_widths) width += w;
  width += (layout.columns - 1) * 14 * S;
  layout.size = cv::Size(static_cast<int>(width),
                         static_cast<int>((2 * kLegendPad + layout.rows * kLegendRow - 4) * S));
  return layout;
}

void DrawLegendSample(cv::Mat& image, const LegendEntry& entry, cv::Point2d left_centre) {
  const double w = kLegendSample * S;
  if (entry.patch) {
    const Color fill = Mix(kWhite, entry.style.color, std::clamp(entry.style.alpha, 0.0, 1.0));
    const cv::Rect box(static_cast<int>(left_centre.x + 5 * S), static_cast<int>(left_centre.y - 5 * S),
                       static_cast<int>(w - 10 * S), 10 * S);
    cv::rectangle(image, box, Bgr(fill), cv::FILLED);
    cv::rectangle(image, box, Bgr(Mix(fill, kBlack, 0.35)), S);
    return;
  }
  Style style = entry.style;
  style.line_width = style.line_width > 0 ? std::max(style.line_width, 1.2) : 0;
  const cv::Rect footprint(static_cast<int>(left_centre.x - S), static_cast<int>(left_centre.y - 12 * S),
                           static_cast<int>(w + 2 * S), 24 * S);
  WithAlpha(image, std::max(style.alpha, 0.8), footprint, [&](cv::Mat& layer) {
    StrokePolyline(layer, {left_centre, {left_centre.x + w, left_centre.y}}, style);
    DrawMarker(layer, {left_centre.x + w / 2, left_centre.y}, style);
  });
}

void DrawLegend(cv::Mat& image, const std::vector<LegendEntry>& entries,
                const LegendLayout& layout, cv::Point top_left, bool framed) {
  const cv::Rect box(top_left, layout.size);
  if (framed) {
    cv::Mat roi = image(box & cv::Rect(0, 0, image.cols, image.rows));
    cv::Mat white(roi.size(), roi.type(), cv::Scalar(255, 255, 255));
    cv::addWeighted(white, 0.88, roi, 0.12, 0, roi);
    cv::rectangle(image, box, Bgr({175, 175, 175}), S);
  }
  double x = top_left.x + kLegendPad * S;
  for (int col = 0; col < layout.columns; ++col) {
    for (int row = 0; row < layout.rows; ++row) {
      const std::size_t i = static_cast<std::size_t>(col * layout.rows + row);
      if (i >= entries.size()) break;
      const double y = top_left.y + (kLegendPad + row * kLegendRow + kLegendText / 2 + 1) * S;
      DrawLegendSample(image, entries[i], {x, y});
      DrawText(image, entries[i].label, {x + (kLegendSample + 6) * S, y}, kLegendText, kBlack,
               Align::kStart, Align::kCentre);
    }
    x += layout.column_widths[col] + 14 * S;
  }
}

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
  enum class Kind { kPolyline, kScatter, kSegments, kPolygon, kBand, kRaster, kText } kind;
  std::vector<double> xs, ys;
  std::vector<Segment> segments;
  Style style;
  Color fill;
  double alpha = 1;
  cv::Mat image;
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
  if (xs.size() != ys.size()) throw std::logic_error("Axes::Plot: xs and ys differ in length");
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
  if (xs.size() != ys.size()) throw std::logic_error("Axes::Scatter: xs and ys differ in length");
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kScatter;
  item->xs = xs;
  item->ys = ys;
  item->style = style;
  item->style.line_width = 0;
  item->label = label;
  items_.push_back(std::move(item));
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
  if (xs.size() != ys.size()) throw std::logic_error("Axes::Polygon: xs and ys differ in length");
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kPolygon;
  item->xs = xs;
  item->ys = ys;
  item->fill = fill;
  item->alpha = alpha;
  item->style = edge;
  item->label = label;
  items_.push_back(std::move(item));
}

void Axes::HorizontalBand(double y0, double y1, Color fill, double alpha, const std::string& label) {
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kBand;
  item->y0 = std::min(y0, y1);
  item->y1 = std::max(y0, y1);
  item->fill = fill;
  item->alpha = alpha;
  item->label = label;
  items_.push_back(std::move(item));
}

void Axes::Raster(const cv::Mat& image, double x0, double x1, double y0, double y1, double alpha) {
  if (image.type() != CV_8UC3 && image.type() != CV_8UC4) {
    throw std::logic_error("Axes::Raster: image must be 8-bit BGR or BGRA");
  }
  auto item = std::make_unique<Item>();
  item->kind = Item::Kind::kRaster;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, item->image, cv::COLOR_BGR2BGRA);
  } else {
    item->image = image.clone();
  }
  item->x0 = x0;
  item->x1 = x1;
  item->y0 = y0;
  item->y1 = y1;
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

// The data range padded by a margin; a degenerate range gets a unit width.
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

// Data -> supersampled pixels inside the plot area (origin at the area's
// top-left corner).
struct Mapping {
  double xlo, xhi, ylo, yhi;
  double width, height;
  cv::Point2d operator()(double x, double y) const {
    return {(x - xlo) / (xhi - xlo) * width, (yhi - y) / (yhi - ylo) * height};
  }
};

}  // namespace

class Renderer {
 public:
  // Draws `axes` into `cell` (supersampled px) of `canvas`.
  static void Draw(const Axes& axes, cv::Mat& canvas, cv::Rect cell);

 private:
  static std::vector<LegendEntry> LegendEntries(const Axes& axes);
  static void DrawItem(const Axes::Item& item, cv::Mat& area, const Mapping& map);
};

std::vector<LegendEntry> Renderer::LegendEntries(const Axes& axes) {
  std::vector<LegendEntry> entries;
  auto seen = [&entries](const std::string& label) {
    return std::any_of(entries.begin(), entries.end(),
                       [&](const LegendEntry& e) { return e.label == label; });
  };
  for (const auto& item : axes.items_) {
    if (item->label.empty() || seen(item->label)) continue;
    LegendEntry entry;
    entry.label = item->label;
    entry.style = item->style;
    if (item->kind == Axes::Item::Kind::kPolygon || item->kind == Axes::Item::Kind::kBand) {
      entry.patch = true;
      entry.style.color = item->fill;
      entry.style.alpha = item->alpha;
    }
    entries.push_back(entry);
  }
  for (const auto& e : axes.extra_legend_) {
    if (!seen(e.label)) entries.push_back(e);
  }
  return entries;
}

void Renderer::DrawItem(const Axes::Item& item, cv::Mat& area, const Mapping& map) {
  using Kind = Axes::Item::Kind;
  switch (item.kind) {
    case Kind::kPolyline:
    case Kind::kScatter: {
      std::vector<cv::Point2d> mapped;
      mapped.reserve(item.xs.size());
      for (std::size_t i = 0; i < item.xs.size(); ++i) {
        mapped.push_back(Finite(item.xs[i]) && Finite(item.ys[i])
                             ? map(item.xs[i], item.ys[i])
                             : cv::Point2d(std::nan(""), std::nan("")));
      }
      std::vector<cv::Point2d> finite;
      for (const auto& p : mapped) {
        if (Finite(p.x)) finite.push_back(p);
      }
      WithAlpha(area, item.style.alpha, Footprint(finite, item.style), [&](cv::Mat& layer) {
        std::vector<cv::Point2d> run;
        auto flush = [&] {
          StrokePolyline(layer, run, item.style);
          run.clear();
        };
        for (const auto& p : mapped) {
          if (!Finite(p.x)) {
            flush();
            continue;
          }
          run.push_back(p);
        }
        flush();
        if (item.style.marker != Marker::kNone) {
          for (const auto& p : finite) DrawMarker(layer, p, item.style);
        }
      });
      return;
    }
    case Kind::kSegments: {
      std::vector<cv::Point2d> ends;
      ends.reserve(2 * item.segments.size());
      for (const Segment& s : item.segments) {
        ends.push_back(map(s.x0, s.y0));
        ends.push_back(map(s.x1, s.y1));
      }
      WithAlpha(area, item.style.alpha, Footprint(ends, item.style), [&](cv::Mat& layer) {
        for (std::size_t i = 0; i + 1 < ends.size(); i += 2) {
          StrokePolyline(layer, {ends[i], ends[i + 1]}, item.style);
        }
      });
      return;
    }
    case Kind::kPolygon: {
      std::vector<cv::Point2d> outline;
      for (std::size_t i = 0; i < item.xs.size(); ++i) outline.push_back(map(item.xs[i], item.ys[i]));
      if (outline.size() < 3) return;
      std::vector<cv::Point> fixed;
      for (const auto& p : outline) fixed.push_back(Fixed(p));
      WithAlpha(area, item.alpha, Footprint(outline, Style{}), [&](cv::Mat& layer) {
        cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{fixed}, Bgr(item.fill), cv::LINE_AA,
                     kShift);
      });
      if (item.style.line_width > 0) {
        outline.push_back(outline.front());
        WithAlpha(area, item.style.alpha, Footprint(outline, item.style),
                  [&](cv::Mat& layer) { StrokePolyline(layer, outline, item.style); });
      }
      return;
    }
    case Kind::kBand: {
      const double top = std::clamp(map(0, item.y1).y, -1.0, area.rows + 1.0);
      const double bottom = std::clamp(map(0, item.y0).y, -1.0, area.rows + 1.0);
      if (bottom - top <= 0) return;
      WithAlpha(area, item.alpha, [&](cv::Mat& layer) {
        cv::rectangle(layer, Fixed({-1, top}), Fixed({area.cols + 1.0, bottom}), Bgr(item.fill),
                      cv::FILLED, cv::LINE_AA, kShift);
      });
      return;
    }
    case Kind::kRaster: {
      // Image pixel (c, r) -> area pixel, row 0 at y1; only the part of the
      // area the image covers is warped and blended.
      const cv::Point2d tl = map(item.x0, item.y1);
      const cv::Point2d br = map(item.x1, item.y0);
      const cv::Rect covered =
          cv::Rect(cv::Point(static_cast<int>(std::floor(tl.x)), static_cast<int>(std::floor(tl.y))),
                   cv::Point(static_cast<int>(std::ceil(br.x)), static_cast<int>(std::ceil(br.y)))) &
          cv::Rect(0, 0, area.cols, area.rows);
      if (covered.empty()) return;
      const double sx = (br.x - tl.x) / item.image.cols;
      const double sy = (br.y - tl.y) / item.image.rows;
      cv::Mat transform =
          (cv::Mat_<double>(2, 3) << sx, 0, tl.x - covered.x, 0, sy, tl.y - covered.y);
      cv::Mat warped;
      cv::warpAffine(item.image, warped, transform, covered.size(), cv::INTER_NEAREST,
                     cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0, 0));
      cv::Mat target = area(covered);
      const int opacity = static_cast<int>(std::lround(std::clamp(item.alpha, 0.0, 1.0) * 256));
      for (int r = 0; r < target.rows; ++r) {
        const cv::Vec4b* src = warped.ptr<cv::Vec4b>(r);
        cv::Vec3b* dst = target.ptr<cv::Vec3b>(r);
        for (int c = 0; c < target.cols; ++c) {
          const int a = src[c][3] * opacity / 255;  // 0..256
          if (a == 0) continue;
          for (int k = 0; k < 3; ++k) {
            dst[c][k] = static_cast<std::uint8_t>((dst[c][k] * (256 - a) + src[c][k] * a) >> 8);
          }
        }
      }
      return;
    }
    case Kind::kText:
      DrawText(area, item.text, map(item.xs[0], item.ys[0]), item.text_height, item.style.color,
               item.horizontal, item.vertical, false, item.halo);
      return;
  }
}

void Renderer::Draw(const Axes& axes, cv::Mat& canvas, cv::Rect cell) {
  using Kind = Axes::Item::Kind;
  if (axes.hidden_) return;
  // Data ranges.
  Range xr, yr;
  for (const auto& item : axes.items_) {
    switch (item->kind) {
      case Kind::kPolyline:
      case Kind::kScatter:
      case Kind::kPolygon:
        for (double x : item->xs) xr.Add(x);
        for (double y : item->ys) yr.Add(y);
        break;
      case Kind::kSegments:
        for (const auto& s : item->segments) {
          xr.Add(s.x0), xr.Add(s.x1), yr.Add(s.y0), yr.Add(s.y1);
        }
        break;
      case Kind::kBand:
        yr.Add(item->y0), yr.Add(item->y1);
        break;
      case Kind::kRaster:
        xr.Add(item->x0), xr.Add(item->x1), yr.Add(item->y0), yr.Add(item->y1);
        break;
      case Kind::kText:
        break;
    }
  }
  Pad(xr, 0.04);
  Pad(yr, 0.05);
  if (Finite(axes.xlo_)) xr.lo = axes.xlo_;
  if (Finite(axes.xhi_)) xr.hi = axes.xhi_;
  if (Finite(axes.ylo_)) yr.lo = axes.ylo_;
  if (Finite(axes.yhi_)) yr.hi = axes.yhi_;
  if (!(xr.hi > xr.lo)) xr.hi = xr.lo + 1;
  if (!(yr.hi > yr.lo)) yr.hi = yr.lo + 1;

  const std::vector<LegendEntry> legend = axes.legend_hidden_ ? std::vector<LegendEntry>{}
                                                              : LegendEntries(axes);
  const LegendLayout legend_layout = MeasureLegend(legend, axes.legend_columns_);
  const bool legend_outside = !legend.empty() && axes.legend_place_ == LegendPlace::kOutsideRight;

  // Margins around the plot area, supersampled px.
  const TextBox tick_box = MeasureText("0", kTickText);
  const int top = (axes.title_.empty() ? 10 : static_cast<int>(kTitleText + 16)) * S;
  const int bottom = static_cast<int>((5 + 5 + kTickText + 6 +
                                       (axes.xlabel_.empty() ? 0 : kLabelText + 8) + 6) * S);
  const int right = 18 * S + (legend_outside ? legend_layout.size.width + 10 * S : 0);
  int left = 0;
  cv::Rect plot;
  Range xv = xr, yv = yr;
  std::vector<double> xticks, yticks;
  std::vector<std::string> xlabels, ylabels;
  for (int pass = 0; pass < 2; ++pass) {
    int widest = 0;
    for (const auto& l : ylabels) widest = std::max(widest, MeasureText(l, kTickText).width);
    if (pass == 0) widest = MeasureText("0.00", kTickText).width;
    if (pass == 0 && !axes.y_tick_labels_.empty()) {
      for (const auto& l : axes.y_tick_labels_) widest = std::max(widest, MeasureText(l, kTickText).width);
    }
    left = static_cast<int>(8 * S + (axes.ylabel_.empty() ? 0 : (kLabelText + 10) * S) + widest +
                            (5 + 5) * S);
    plot = cv::Rect(cell.x + left, cell.y + top, std::max(10, cell.width - left - right),
                    std::max(10, cell.height - top - bottom));
    xv = xr;
    yv = yr;
    if (axes.equal_aspect_) {
      const double scale = std::min(plot.width / (xr.hi - xr.lo), plot.height / (yr.hi - yr.lo));
      const double xc = (xr.lo + xr.hi) / 2, yc = (yr.lo + yr.hi) / 2;
      const double xs = plot.width / scale / 2, ys = plot.height / scale / 2;
      xv.lo = xc - xs, xv.hi = xc + xs, yv.lo = yc - ys, yv.hi = yc + ys;
    }
    const int xtarget = std::clamp(plot.width / (80 * S), 3, 10);
    const int ytarget = std::clamp(plot.height / (55 * S), 3, 10);
    xticks = NiceTicks(xv.lo, xv.hi, xtarget, axes.integer_x_ticks_);
    xlabels = TickLabels(xticks);
    if (axes.y_tick_positions_.empty()) {
      yticks = NiceTicks(yv.lo, yv.hi, ytarget);
      ylabels = TickLabels(yticks);
    } else {
      yticks = axes.y_tick_positions_;
      ylabels = axes.y_tick_labels_;
      ylabels.resize(yticks.size());
    }
  }
  const Mapping map{xv.lo, xv.hi, yv.lo, yv.hi, static_cast<double>(plot.width),
                    static_cast<double>(plot.height)};
  cv::Mat area = canvas(plot);

  const Color grid{232, 232, 232};
  if (axes.grid_) {
    for (double t : xticks) {
      const double x = map(t, 0).x;
      cv::line(area, Fixed({x, 0}), Fixed({x, static_cast<double>(plot.height)}), Bgr(grid), S,
               cv::LINE_AA, kShift);
    }
    for (double t : yticks) {
      const double y = map(0, t).y;
      cv::line(area, Fixed({0, y}), Fixed({static_cast<double>(plot.width), y}), Bgr(grid), S,
               cv::LINE_AA, kShift);
    }
  }
  for (const auto& item : axes.items_) DrawItem(*item, area, map);

  // Frame, ticks and tick labels.
  const Color ink{40, 40, 40};
  cv::rectangle(canvas, plot, Bgr({90, 90, 90}), S);
  for (std::size_t i = 0; i < xticks.size(); ++i) {
    const double x = plot.x + map(xticks[i], 0).x;
    const double y = plot.y + plot.height;
    cv::line(canvas, Fixed({x, y}), Fixed({x, y + 5 * S}), Bgr(ink), S, cv::LINE_AA, kShift);
    DrawText(canvas, xlabels[i], {x, y + 10 * S}, kTickText, ink, Align::kCentre, Align::kStart);
  }
  for (std::size_t i = 0; i < yticks.size(); ++i) {
    const double x = plot.x;
    const double y = plot.y + map(0, yticks[i]).y;
    cv::line(canvas, Fixed({x - 5 * S, y}), Fixed({x, y}), Bgr(ink), S, cv::LINE_AA, kShift);
    DrawText(canvas, ylabels[i], {x - 9 * S, y}, kTickText, ink, Align::kEnd, Align::kCentre);
  }
  if (!axes.xlabel_.empty()) {
    DrawText(canvas, axes.xlabel_,
             {plot.x + plot.width / 2.0, plot.y + plot.height + (10 + kTickText + 8) * S + tick_box.baseline},
             kLabelText, kBlack, Align::kCentre, Align::kStart);
  }
  if (!axes.ylabel_.empty()) {
    DrawVerticalText(canvas, axes.ylabel_, {cell.x + (8 + kLabelText / 2 + 1) * S, plot.y + plot.height / 2.0},
                     kLabelText, kBlack);
  }
  if (!axes.title_.empty()) {
    DrawText(canvas, axes.title_, {plot.x + plot.width / 2.0, cell.y + 8.0 * S}, kTitleText, kBlack,
             Align::kCentre, Align::kStart, true);
  }

  if (legend.empty()) return;
  const cv::Size ls = legend_layout.size;
  const int inset = 8 * S;
  if (legend_outside) {
    DrawLegend(canvas, legend, legend_layout, {plot.x + plot.width + 10 * S, plot.y}, false);
    return;
  }
  std::vector<std::pair<LegendPlace, cv::Point>> corners = {
      {LegendPlace::kUpperRight, {plot.width - inset - ls.width, inset}},
      {LegendPlace::kUpperLeft, {inset, inset}},
      {LegendPlace::kLowerRight, {plot.width - inset - ls.width, plot.height - inset - ls.height}},
      {LegendPlace::kLowerLeft, {inset, plot.height - inset - ls.height}}};
  cv::Point chosen = corners[0].second;
  if (axes.legend_place_ == LegendPlace::kBest) {
    // The corner that hides the fewest drawn points.
    long best = -1;
    for (const auto& [place, corner] : corners) {
      const cv::Rect box(corner, ls);
      long covered = 0;
      for (const auto& item : axes.items_) {
        if (item->kind == Kind::kSegments) {
          for (const auto& s : item->segments) {
            covered += box.contains(map((s.x0 + s.x1) / 2, (s.y0 + s.y1) / 2)) ? 1 : 0;
          }
        }
        if (item->kind == Kind::kRaster) {
          // A raster counts by its footprint, in units of about one point.
          const cv::Point2d a = map(item->x0, item->y1), b = map(item->x1, item->y0);
          const cv::Rect2d footprint(a, b);
          covered += static_cast<long>((footprint & cv::Rect2d(box)).area() / (64.0 * S * S));
        }
        if (item->kind != Kind::kPolyline && item->kind != Kind::kScatter &&
            item->kind != Kind::kPolygon) {
          continue;
        }
        for (std::size_t i = 0; i < item->xs.size(); ++i) {
          covered += box.contains(map(item->xs[i], item->ys[i])) ? 4 : 0;
        }
      }
      if (best < 0 || covered < best) {
        best = covered;
        chosen = corner;
      }
    }
  } else {
    for (const auto& [place, corner] : corners) {
      if (place == axes.legend_place_) chosen = corner;
    }
  }
  DrawLegend(canvas, legend, legend_layout, chosen + plot.tl(), true);
}

// --- figure ---------------------------------------------------------------

Figure::Figure(int width, int height, int rows, int cols)
    : width_(width), height_(height), rows_(rows), cols_(cols) {
  if (rows < 1 || cols < 1 || width < 50 || height < 50) {
    throw std::logic_error("Figure: bad size or panel grid");
  }
  axes_.resize(static_cast<std::size_t>(rows * cols));
}

Axes& Figure::At(int row, int col) {
  if (row < 0 || row >= rows_ || col < 0 || col >= cols_) {
    throw std::logic_error("Figure::At: no such panel");
  }
  return axes_[static_cast<std::size_t>(row * cols_ + col)];
}

cv::Mat Figure::Render() const {
  cv::Mat canvas(height_ * S, width_ * S, CV_8UC3, cv::Scalar(255, 255, 255));
  int top = 0;
  if (!title_.empty()) {
    DrawText(canvas, title_, {canvas.cols / 2.0, 10.0 * S}, kFigureTitleText, kBlack, Align::kCentre,
             Align::kStart, true);
    top = static_cast<int>((kFigureTitleText + 22) * S);
  }
  int bottom = 0;
  // The shared legend: rows of entries across the figure, centred.
  std::vector<std::vector<std::size_t>> legend_rows;
  if (!shared_legend_.empty()) {
    const double available = canvas.cols - 40.0 * S;
    double used = 0;
    legend_rows.emplace_back();
    for (std::size_t i = 0; i < shared_legend_.size(); ++i) {
      const double w = (kLegendSample + 8) * S +
                       MeasureText(shared_legend_[i].label, kLegendText).width + 18 * S;
      if (used + w > available && !legend_rows.back().empty()) {
        legend_rows.emplace_back();
        used = 0;
      }
      legend_rows.back().push_back(i);
      used += w;
    }
    bottom = static_cast<int>((legend_rows.size() * kLegendRow + 12) * S);
  }
  const int cell_w = canvas.cols / cols_;
  const int cell_h = (canvas.rows - top - bottom) / rows_;
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      Renderer::Draw(axes_[static_cast<std::size_t>(r * cols_ + c)], canvas,
                     cv::Rect(c * cell_w, top + r * cell_h, cell_w, cell_h));
    }
  }
  double y = canvas.rows - bottom + 4.0 * S + kLegendText / 2 * S;
  for (const auto& row : legend_rows) {
    double width = 0;
    std::vector<double> widths;
    for (std::size_t i : row) {
      widths.push_back((kLegendSample + 8) * S + MeasureText(shared_legend_[i].label, kLegendText).width);
      width += widths.back() + (widths.size() > 1 ? 18 * S : 0);
    }
    double x = (canvas.cols - width) / 2;
    for (std::size_t k = 0; k < row.size(); ++k) {
      DrawLegendSample(canvas, shared_legend_[row[k]], {x, y});
      DrawText(canvas, shared_legend_[row[k]].label, {x + (kLegendSample + 6) * S, y}, kLegendText,
               kBlack, Align::kStart, Align::kCentre);
      x += widths[k] + 18 * S;
    }
    y += kLegendRow * S;
  }
  cv::Mat result;
  cv::resize(canvas, result, cv::Size(width_, height_), 0, 0, cv::INTER_AREA);
  return result;
}

std::vector<std::uint8_t> EncodePng(const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw std::runtime_error("PNG encoding failed");
  }
  return bytes;
}

}  // namespace demoplan::plot
