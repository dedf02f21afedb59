// Pictures a person would rather look at than read: line charts of mIoU over time (one line
// per method, smoothed, sequence boundaries marked), labelled scatter charts (cost against
// gain) and side-by-side prediction panels.
// Drawn on a plain RGB canvas with a built-in 5x7 font, written as PNG.
#pragma once
#include <cmath>
#include <string>
#include <vector>

#include "comac/data/classes.h"
#include "comac/data/frame.h"
#include "comac/data/io/png.h"

namespace comac::eval {

struct Series {
  std::string name;
  std::vector<double> values;  // one per frame, NaN for none
  data::Rgb8 colour;
};

struct LineChart {
  std::string title, y_label = "mIoU %", x_label = "frame";
  std::vector<Series> series;
  std::vector<std::pair<int64_t, std::string>> marks;  // (frame index, label) at sequence starts
  int smooth = 5;  // moving average window (frames)
  int width = 960, height = 420;
  double y_min = 0, y_max = 100;
};

data::Rgb8Image render_line_chart(const LineChart& chart);

struct ScatterPoint {
  std::string label;
  double x = 0, y = 0, size = 0;  // drawn as the disc's size, from the chart's least to its most
  data::Rgb8 colour;
};

struct ScatterChart {
  std::string title, subtitle, x_label, y_label, size_label;  // size_label: what the disc size shows
  // Points below y_floor (NaN: none) sit on the floor, their value added to their label, so
  // that one far-off point does not flatten the rest.
  double y_floor = NAN;
  std::vector<ScatterPoint> points;
  std::vector<size_t> front;  // points joined by a line in order of x (e.g. a Pareto front)
  std::vector<std::pair<data::Rgb8, std::string>> legend;  // colour keys, listed right of the plot
  // Polylines under the points (a roofline's ceilings), each listed in the legend.
  struct Line {
    std::vector<std::pair<double, double>> xy;
    data::Rgb8 colour;
    std::string label;
  };
  std::vector<Line> lines;
  // Both axes log10 (every x and y must be > 0), ticks at the decades, no line at y = 0.
  bool log_axes = false;
  int width = 960, height = 480;
};

// Labelled discs on linear axes padded around the points (and y = 0), a dark line at y = 0;
// or on log axes (log_axes) padded around the points and lines.
data::Rgb8Image render_scatter(const ScatterChart& chart);
// Panels side by side (same height), each with a caption above it.
data::Rgb8Image hstack_panels(const std::vector<data::Rgb8Image>& panels, const std::vector<std::string>& captions);
// Text onto an image at (x, y), scale 1 = 5x7 pixels per glyph (lower case drawn as upper).
void draw_text(data::Rgb8Image& img, int64_t x, int64_t y, const std::string& text, data::Rgb8 colour, int scale = 1);
// A colour for series i (distinct for the first 12).
data::Rgb8 series_colour(size_t i);

}  // namespace comac::eval
