#include "comac/eval/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace comac::eval {

namespace {
// 5x7 glyphs, one byte per row, the low 5 bits left to right (bit 4 = leftmost column).
struct Glyph {
  char c;
  uint8_t rows[7];
};
const Glyph kFont[] = {
    {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},     {'2', {14, 17, 1, 2, 4, 8, 31}},
    {'3', {31, 2, 4, 2, 1, 17, 14}},     {'4', {2, 6, 10, 18, 31, 2, 2}},    {'5', {31, 16, 30, 1, 1, 17, 14}},
    {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},      {'8', {14, 17, 17, 14, 17, 17, 14}},
    {'9', {14, 17, 17, 15, 1, 2, 12}},   {'A', {14, 17, 17, 31, 17, 17, 17}}, {'B', {30, 17, 17, 30, 17, 17, 30}},
    {'C', {14, 17, 16, 16, 16, 17, 14}}, {'D', {28, 18, 17, 17, 17, 18, 28}}, {'E', {31, 16, 16, 30, 16, 16, 31}},
    {'F', {31, 16, 16, 30, 16, 16, 16}}, {'G', {14, 17, 16, 23, 17, 17, 15}}, {'H', {17, 17, 17, 31, 17, 17, 17}},
    {'I', {14, 4, 4, 4, 4, 4, 14}},      {'J', {7, 2, 2, 2, 2, 18, 12}},     {'K', {17, 18, 20, 24, 20, 18, 17}},
    {'L', {16, 16, 16, 16, 16, 16, 31}}, {'M', {17, 27, 21, 21, 17, 17, 17}}, {'N', {17, 17, 25, 21, 19, 17, 17}},
    {'O', {14, 17, 17, 17, 17, 17, 14}}, {'P', {30, 17, 17, 30, 16, 16, 16}}, {'Q', {14, 17, 17, 17, 21, 18, 13}},
    {'R', {30, 17, 17, 30, 20, 18, 17}}, {'S', {15, 16, 16, 14, 1, 1, 30}},  {'T', {31, 4, 4, 4, 4, 4, 4}},
    {'U', {17, 17, 17, 17, 17, 17, 14}}, {'V', {17, 17, 17, 17, 17, 10, 4}}, {'W', {17, 17, 17, 21, 21, 21, 10}},
    {'X', {17, 17, 10, 4, 10, 17, 17}},  {'Y', {17, 17, 17, 10, 4, 4, 4}},   {'Z', {31, 1, 2, 4, 8, 16, 31}},
    {'-', {0, 0, 0, 31, 0, 0, 0}},       {'.', {0, 0, 0, 0, 0, 12, 12}},     {':', {0, 12, 12, 0, 12, 12, 0}},
    {'%', {24, 25, 2, 4, 8, 19, 3}},     {'/', {0, 1, 2, 4, 8, 16, 0}},      {'(', {2, 4, 8, 8, 8, 4, 2}},
    {')', {8, 4, 2, 2, 2, 4, 8}},        {'+', {0, 4, 4, 31, 4, 4, 0}},      {'_', {0, 0, 0, 0, 0, 0, 31}},
    {',', {0, 0, 0, 0, 12, 4, 8}},       {'=', {0, 0, 31, 0, 31, 0, 0}},     {'#', {10, 10, 31, 10, 31, 10, 10}},
};

const Glyph* glyph(char c) {
  if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

void put(data::Rgb8Image& img, int64_t x, int64_t y, data::Rgb8 c) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  uint8_t* p = img.at(y, x);
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

void line(data::Rgb8Image& img, double x0, double y0, double x1, double y1, data::Rgb8 c, int thick = 1) {
  const int steps = static_cast<int>(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    const int64_t x = std::lround(x0 + t * (x1 - x0)), y = std::lround(y0 + t * (y1 - y0));
    for (int dx = 0; dx < thick; ++dx)
      for (int dy = 0; dy < thick; ++dy) put(img, x + dx, y + dy, c);
  }
}

data::Rgb8Image canvas(int64_t w, int64_t h, data::Rgb8 bg) {
  data::Rgb8Image img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<size_t>(w * h * 3));
  for (int64_t i = 0; i < w * h; ++i) {
    img.rgb[3 * i] = bg.r;
    img.rgb[3 * i + 1] = bg.g;
    img.rgb[3 * i + 2] = bg.b;
  }
  return img;
}

std::vector<double> smoothed(const std::vector<double>& v, int w) {
  std::vector<double> out(v.size(), NAN);
  for (size_t i = 0; i < v.size(); ++i) {
    double s = 0;
    int n = 0;
    for (int64_t j = static_cast<int64_t>(i) - w / 2; j <= static_cast<int64_t>(i) + w / 2; ++j)
      if (j >= 0 && j < static_cast<int64_t>(v.size()) && std::isfinite(v[j])) {
        s += v[j];
        n++;
      }
    if (n) out[i] = s / n;
  }
  return out;
}
}  // namespace

void draw_text(data::Rgb8Image& img, int64_t x, int64_t y, const std::string& text, data::Rgb8 colour, int scale) {
  for (char ch : text) {
    if (const Glyph* g = glyph(ch))
      for (int r = 0; r < 7; ++r)
        for (int col = 0; col < 5; ++col)
          if (g->rows[r] & (16 >> col))
            for (int a = 0; a < scale; ++a)
              for (int b = 0; b < scale; ++b) put(img, x + col * scale + a, y + r * scale + b, colour);
    x += 6 * scale;
  }
}

data::Rgb8 series_colour(size_t i) {
  static const data::Rgb8 k[] = {{120, 120, 120}, {214, 39, 40},  {31, 119, 180}, {44, 160, 44},
                                 {255, 127, 14},  {148, 103, 189}, {140, 86, 75}, {227, 119, 194},
                                 {23, 190, 207},  {188, 189, 34},  {0, 0, 0},     {255, 187, 120}};
  return k[i % 12];
}

data::Rgb8Image render_line_chart(const LineChart& c) {
  const data::Rgb8 white{255, 255, 255}, black{0, 0, 0}, grid{225, 225, 225}, dark{90, 90, 90};
  data::Rgb8Image img = canvas(c.width, c.height, white);
  const int64_t left = 56, right = c.width - 170, top = 34, bottom = c.height - 40;
  draw_text(img, left, 10, c.title, black, 2);
  size_t frames = 0;
  for (auto& s : c.series) frames = std::max(frames, s.values.size());
  auto X = [&](double i) { return left + (right - left) * (frames > 1 ? i / (frames - 1) : 0.5); };
  auto Y = [&](double v) { return bottom - (bottom - top) * (v - c.y_min) / (c.y_max - c.y_min); };
  for (int t = 0; t <= 5; ++t) {  // horizontal grid and labels
    const double v = c.y_min + (c.y_max - c.y_min) * t / 5.0;
    line(img, left, Y(v), right, Y(v), grid);
    char b[16];
    std::snprintf(b, sizeof b, "%.0f", v);
    draw_text(img, left - 8 - 6 * static_cast<int64_t>(std::strlen(b)), static_cast<int64_t>(Y(v)) - 3, b, dark);
  }
  draw_text(img, 4, top - 14, c.y_label, dark);
  for (auto& [i, label] : c.marks) {  // sequence starts
    line(img, X(static_cast<double>(i)), top, X(static_cast<double>(i)), bottom, grid);
    draw_text(img, static_cast<int64_t>(X(static_cast<double>(i))) + 2, bottom + 6, label, dark);
  }
  line(img, left, top, left, bottom, dark);
  line(img, left, bottom, right, bottom, dark);
  for (size_t si = 0; si < c.series.size(); ++si) {
    const Series& s = c.series[si];
    std::vector<double> v = smoothed(s.values, c.smooth);
    for (size_t i = 1; i < v.size(); ++i)
      if (std::isfinite(v[i - 1]) && std::isfinite(v[i]))
        line(img, X(static_cast<double>(i - 1)), Y(v[i - 1]), X(static_cast<double>(i)), Y(v[i]), s.colour, 2);
    const int64_t ly = top + 8 + 16 * static_cast<int64_t>(si);
    line(img, right + 12, ly + 3, right + 30, ly + 3, s.colour, 2);
    draw_text(img, right + 36, ly, s.name, black);
  }
  draw_text(img, (left + right) / 2 - 3 * static_cast<int64_t>(c.x_label.size()), c.height - 14, c.x_label, dark);
  return img;
}

data::Rgb8Image render_scatter(const ScatterChart& c) {
  const data::Rgb8 white{255, 255, 255}, black{0, 0, 0}, grid{225, 225, 225}, dark{90, 90, 90};
  data::Rgb8Image img = canvas(c.width, c.height, white);
  const int64_t left = 64, right = c.width - 230, top = 52, bottom = c.height - 40;
  draw_text(img, left, 8, c.title, black, 2);
  draw_text(img, left, 28, c.subtitle, dark);
  if (c.points.empty()) return img;
  auto shown_y = [&](const ScatterPoint& p) { return std::isnan(c.y_floor) ? p.y : std::max(p.y, c.y_floor); };
  const bool lg = c.log_axes;
  auto T = [&](double v) { return lg ? std::log10(v) : v; };  // axis coordinate of a value
  double x0 = T(c.points[0].x), x1 = x0, y0 = lg ? T(shown_y(c.points[0])) : 0, y1 = y0, s0 = c.points[0].size,
         s1 = s0;
  for (const ScatterPoint& p : c.points) {
    x0 = std::min(x0, T(p.x)), x1 = std::max(x1, T(p.x));
    y0 = std::min(y0, T(shown_y(p))), y1 = std::max(y1, T(shown_y(p)));
    s0 = std::min(s0, p.size), s1 = std::max(s1, p.size);
  }
  if (lg)  // the lines' ends within the points' x span set the y span too
    for (const auto& l : c.lines)
      for (const auto& [x, y] : l.xy)
        if (T(x) >= x0 && T(x) <= x1) y0 = std::min(y0, T(y)), y1 = std::max(y1, T(y));
  const double px = std::max(1e-9, x1 - x0) * 0.08 + (x1 == x0), py = std::max(1e-9, y1 - y0) * 0.1 + (y1 == y0);
  x0 -= px, x1 += px, y0 -= py, y1 += py;
  auto X = [&](double v) { return left + (right - left) * (T(v) - x0) / (x1 - x0); };
  auto Y = [&](double v) { return bottom - (bottom - top) * (T(v) - y0) / (y1 - y0); };
  // Ticks: six even steps, or on log axes every decade in range (values shown as they are).
  auto ticks = [&](double a, double b) {
    std::vector<double> t;
    if (lg)
      for (double k = std::ceil(a); k <= b; ++k) t.push_back(std::pow(10.0, k));
    else
      for (int i = 0; i <= 5; ++i) t.push_back(a + (b - a) * i / 5.0);
    return t;
  };
  for (double vy : ticks(y0, y1)) {
    char b[24];
    line(img, left, Y(vy), right, Y(vy), grid);
    std::snprintf(b, sizeof b, lg ? "%g" : "%.1f", vy);
    draw_text(img, left - 8 - 6 * static_cast<int64_t>(std::strlen(b)), static_cast<int64_t>(Y(vy)) - 3, b, dark);
  }
  for (double vx : ticks(x0, x1)) {
    char b[24];
    line(img, X(vx), top, X(vx), bottom, grid);
    std::snprintf(b, sizeof b, lg ? "%g" : "%.0f", vx);
    draw_text(img, static_cast<int64_t>(X(vx)) - 3 * static_cast<int64_t>(std::strlen(b)), bottom + 6, b, dark);
  }
  if (!lg) line(img, left, Y(0), right, Y(0), dark);
  for (const auto& l : c.lines)  // clipped to the plot
    for (size_t i = 1; i < l.xy.size(); ++i) {
      const int n = 200;  // in steps, so that a clipped segment keeps its visible part
      for (int k = 0; k < n; ++k) {
        auto at = [&](double t) {
          const double ax = T(l.xy[i - 1].first) + t * (T(l.xy[i].first) - T(l.xy[i - 1].first));
          const double ay = T(l.xy[i - 1].second) + t * (T(l.xy[i].second) - T(l.xy[i - 1].second));
          return std::pair<double, double>(left + (right - left) * (ax - x0) / (x1 - x0),
                                           bottom - (bottom - top) * (ay - y0) / (y1 - y0));
        };
        const auto [xa, ya] = at(static_cast<double>(k) / n);
        const auto [xb, yb] = at(static_cast<double>(k + 1) / n);
        if (std::min(xa, xb) >= left && std::max(xa, xb) <= right && std::min(ya, yb) >= top &&
            std::max(ya, yb) <= bottom)
          line(img, xa, ya, xb, yb, l.colour, 2);
      }
    }
  line(img, left, top, left, bottom, dark);
  line(img, left, bottom, right, bottom, dark);
  draw_text(img, 4, top - 14, c.y_label, dark);
  draw_text(img, (left + right) / 2 - 3 * static_cast<int64_t>(c.x_label.size()), c.height - 14, c.x_label, dark);
  std::vector<size_t> f = c.front;
  std::sort(f.begin(), f.end(), [&](size_t a, size_t b) { return c.points.at(a).x < c.points.at(b).x; });
  for (size_t i = 1; i < f.size(); ++i)
    line(img, X(c.points[f[i - 1]].x), Y(shown_y(c.points[f[i - 1]])), X(c.points[f[i]].x), Y(shown_y(c.points[f[i]])),
         black, 2);
  auto radius = [&](double s) { return 3.0 + 9.0 * std::sqrt(s1 > s0 ? (s - s0) / (s1 - s0) : 0.5); };
  for (const ScatterPoint& p : c.points) {
    const double cx = X(p.x), cy = Y(shown_y(p)), r = radius(p.size);
    for (int64_t dy = -static_cast<int64_t>(r); dy <= static_cast<int64_t>(r); ++dy)
      for (int64_t dx = -static_cast<int64_t>(r); dx <= static_cast<int64_t>(r); ++dx)
        if (dx * dx + dy * dy <= r * r) put(img, static_cast<int64_t>(cx) + dx, static_cast<int64_t>(cy) + dy, p.colour);
  }
  std::vector<std::array<int64_t, 4>> placed;  // label boxes x0, y0, x1, y1 drawn so far
  for (const ScatterPoint& p : c.points) {  // labels over every disc, moved down past earlier ones
    const double cx = X(p.x), cy = Y(shown_y(p)), r = radius(p.size);
    char v[32] = "";
    if (shown_y(p) != p.y) std::snprintf(v, sizeof v, " (%.1f, off scale)", p.y);
    const std::string text = p.label + v;
    const int64_t x = static_cast<int64_t>(cx + r) + 3, w = 6 * static_cast<int64_t>(text.size());
    int64_t y = static_cast<int64_t>(cy) - 3;
    for (bool clash = true; clash;) {
      clash = false;
      for (const auto& b : placed)
        if (x < b[2] && b[0] < x + w && y < b[3] && b[1] < y + 9) clash = true;
      if (clash) y += 10;
    }
    placed.push_back({x, y, x + w, y + 9});
    draw_text(img, x, y, text, black);
  }
  int64_t ly = top + 8;
  for (const auto& [colour, text] : c.legend) {
    for (int64_t dy = 0; dy < 7; ++dy)
      for (int64_t dx = 0; dx < 7; ++dx) put(img, right + 14 + dx, ly + dy, colour);
    draw_text(img, right + 26, ly, text, black);
    ly += 16;
  }
  for (const auto& l : c.lines) {
    line(img, right + 12, ly + 3, right + 22, ly + 3, l.colour, 2);
    draw_text(img, right + 26, ly, l.label, black);
    ly += 16;
  }
  if (!c.front.empty()) {
    line(img, right + 12, ly + 3, right + 22, ly + 3, black, 2);
    draw_text(img, right + 26, ly, "pareto front", black);
    ly += 16;
  }
  char b[96];
  std::snprintf(b, sizeof b, "disc size: %s %.0f-%.0f", c.size_label.c_str(), s0, s1);
  draw_text(img, right + 12, ly, b, dark);
  return img;
}

data::Rgb8Image hstack_panels(const std::vector<data::Rgb8Image>& panels, const std::vector<std::string>& captions) {
  int64_t w = 0, h = 0;
  for (auto& p : panels) {
    w += p.width + 6;
    h = std::max(h, p.height);
  }
  data::Rgb8Image img = canvas(std::max<int64_t>(w, 1), h + 16, {255, 255, 255});
  int64_t x = 0;
  for (size_t i = 0; i < panels.size(); ++i) {
    const auto& p = panels[i];
    for (int64_t r = 0; r < p.height; ++r) std::memcpy(img.at(16 + r, x), p.at(r, 0), static_cast<size_t>(3 * p.width));
    if (i < captions.size()) draw_text(img, x + 2, 4, captions[i], {0, 0, 0});
    x += p.width + 6;
  }
  return img;
}

}  // namespace comac::eval
