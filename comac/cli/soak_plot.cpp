#include "comac/cli/soak_plot.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "comac/eval/plot.h"
#include "tensor/error.h"
#include "comac/util/json.h"

namespace comac::cli {

namespace {
struct SoakCurve {
  std::string name;
  int64_t window = 0;
  double run_miou = 0;          // the whole run's xM mIoU, percent
  std::vector<double> miou;     // per window, percent
  std::vector<int64_t> resets;  // frames after which the method was reset
};

SoakCurve read_curve(const std::string& input) {
  const size_t eq = input.find('=');
  const std::string path = eq == std::string::npos ? input : input.substr(eq + 1);
  const json::Value v = json::parse_file(path);
  SoakCurve c;
  COMAC_CHECK(v.has("xm_miou_windows") && v.has("window"), "comac soak --plot: ", path,
              " has no per-window mIoU (xm_miou_windows, window): a soak result of an older comac?");
  c.window = v.at("window").as_int();
  c.run_miou = v.at("xm_miou").as_number();
  for (const json::Value& x : v.at("xm_miou_windows").as_array()) c.miou.push_back(x.as_number());
  if (v.has("resets"))
    for (const json::Value& x : v.at("resets").as_array()) c.resets.push_back(x.as_int());
  if (eq != std::string::npos) {
    c.name = input.substr(0, eq);
  } else {
    c.name = v.at("method").as_string();
    if (v.has("drift_guard") && v.at("drift_guard").as_string() != "off") c.name += " + drift guard";
    if (v.has("reset_every") && v.at("reset_every").as_int() > 0)
      c.name += " + reset every " + std::to_string(v.at("reset_every").as_int());
  }
  return c;
}
}  // namespace

void plot_soaks(const std::vector<std::string>& inputs, const std::string& png) {
  COMAC_CHECK(!inputs.empty(), "comac soak --plot: no soak results given");
  std::vector<SoakCurve> curves;
  for (const std::string& in : inputs) curves.push_back(read_curve(in));
  for (const SoakCurve& c : curves)
    COMAC_CHECK(c.window == curves[0].window, "comac soak --plot: ", c.name, " has windows of ", c.window,
                " frames, ", curves[0].name, " of ", curves[0].window, ": the curves would not line up");
  eval::LineChart chart;
  chart.title = "xM mIoU of each " + std::to_string(curves[0].window) + "-frame window";
  chart.smooth = 1;
  chart.width = 720;  // one point a window: 20 windows over 10,000 frames
  double lo = 100, hi = 0;
  size_t windows = 0;
  for (size_t i = 0; i < curves.size(); ++i) {
    chart.series.push_back({curves[i].name, curves[i].miou, eval::series_colour(i)});
    for (double x : curves[i].miou) lo = std::min(lo, x), hi = std::max(hi, x);
    windows = std::max(windows, curves[i].miou.size());
    // A reset marked at the window it falls in (x is the window index), R and the line's number.
    for (int64_t r : curves[i].resets)
      chart.marks.push_back({r / curves[i].window, "R" + std::to_string(i + 1)});
  }
  chart.x_label = "window (" + std::to_string(curves[0].window) + " frames each); R<n>: line n reset there";
  chart.y_min = std::floor(lo - 1);
  chart.y_max = std::ceil(hi + 1);
  std::filesystem::path out(png);
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  data::write_png_rgb8(png, eval::render_line_chart(chart));
  std::filesystem::path csv = out;
  csv.replace_extension(".csv");
  std::ofstream f(csv);
  COMAC_CHECK(f.good(), "comac soak --plot: cannot write ", csv.string());
  f << "frames_to";
  for (const SoakCurve& c : curves) f << ',' << c.name;
  f << '\n';
  for (size_t w = 0; w < windows; ++w) {
    f << (w + 1) * curves[0].window;
    for (const SoakCurve& c : curves) {
      f << ',';
      if (w < c.miou.size()) f << c.miou[w];
    }
    f << '\n';
  }
  std::printf("comac soak --plot: %s and %s (%zu curves, %zu windows)\n", png.c_str(), csv.string().c_str(),
              curves.size(), windows);
  // Against the first curve (e.g. Source), window by window over the windows both have.
  const SoakCurve& ref = curves[0];
  std::printf("\n| run | xM mIoU, whole run | mean of windows | worst window - %s (window) | windows below %s | "
              "resets |\n|---|---|---|---|---|---|\n",
              ref.name.c_str(), ref.name.c_str());
  for (const SoakCurve& c : curves) {
    double mean = 0, worst = INFINITY;
    size_t worst_at = 0, below = 0, n = std::min(c.miou.size(), ref.miou.size());
    for (double x : c.miou) mean += x / static_cast<double>(c.miou.size());
    for (size_t w = 0; w < n; ++w) {
      const double d = c.miou[w] - ref.miou[w];
      if (d < worst) worst = d, worst_at = w;
      below += d < 0;
    }
    std::printf("| %s | %.2f | %.2f | %+.2f (%zu) | %zu of %zu | %zu |\n", c.name.c_str(), c.run_miou, mean, worst,
                worst_at + 1, below, n, c.resets.size());
  }
}

}  // namespace comac::cli
