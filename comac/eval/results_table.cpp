#include "comac/eval/results_table.h"

#include <cmath>
#include <cstdio>

#include "tensor/error.h"

namespace comac::eval {

std::string markdown_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                           const std::vector<Align>& align) {
  COMAC_CHECK(!header.empty(), "markdown_table: a table without columns");
  COMAC_CHECK(align.size() <= header.size(), "markdown_table: ", align.size(), " alignments for ", header.size(),
              " columns");
  auto line = [](const std::vector<std::string>& cells) {
    std::string l = "|";
    for (const std::string& c : cells) l += " " + c + " |";
    return l + "\n";
  };
  std::string t = line(header) + "|";
  for (size_t c = 0; c < header.size(); ++c) {
    const Align a = c < align.size() ? align[c] : Align::None;
    t += a == Align::Left ? ":---|" : a == Align::Right ? "---:|" : a == Align::Center ? ":---:|" : "---|";
  }
  t += "\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    COMAC_CHECK(rows[r].size() == header.size(), "markdown_table: row ", r, " has ", rows[r].size(),
                " cells, the header ", header.size());
    t += line(rows[r]);
  }
  return t;
}

std::string fixed(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string method_type(const std::string& m) {
  if (m == "source") return "";
  if (m == "pslabel" || m == "tent" || m == "lame") return "TTA";
  if (m == "xmuda_pl" || m == "mmtta" || m == "latte") return "MM-TTA";
  if (m == "cotta" || m == "eata" || m == "eta") return "CTTA";
  if (m == "mmtta_rs" || m == "comac") return "MM-CTTA";
  if (m == "bn" || m == "comac-static") return "beyond the paper";  // methods::tier_names()
  return "";
}

bool paper_method(const std::string& m) {
  // The rows of the paper's Table 1; ETA (EATA without its Fisher term) and the tiers are ours.
  static const char* const paper[] = {"source", "pslabel",  "tent",  "lame", "xmuda_pl",
                                      "mmtta",  "mmtta_rs", "cotta", "eata", "comac"};
  for (const char* p : paper)
    if (m == p) return true;
  return false;
}

const char* const kBeyondPaperMark = " \u2020";
const char* const kBeyondPaperLegend =
    "\u2020 beyond the paper: a method or setting its Table 1 does not report (ours, not a reproduction).";

TableRow row_from_run_json(const json::Value& run, const std::string& label, const std::string& type) {
  TableRow r;
  r.label = label;
  r.type = type;
  for (const json::Value& s : run.at("sequences").as_array("sequences")) {
    r.sequences.push_back(s.at("name").as_string("sequence name"));
    r.miou.push_back(s.at("xm").at("miou").as_number("xm miou"));
  }
  r.avg = run.at("average_miou").at("xm").as_number("average xm miou");
  r.ms_per_frame = run.at("ms_per_frame").as_number("ms_per_frame");
  r.peak_mb = run.at("peak_rss_bytes").as_number("peak_rss_bytes") / 1048576.0;
  if (run.has("frame_miou"))
    for (const json::Value& v : run.at("frame_miou").as_array("frame_miou"))
      r.curve.push_back(v.is_null() ? NAN : v.as_number("frame_miou"));
  return r;
}

namespace {
std::string f1(double v) { return fixed(v, 1); }

bool any_means(const std::vector<TableRow>& rows) {
  for (auto& r : rows)
    if (r.n > 1) return true;
  return false;
}

// Column col of a row (col == sequences: the average) and its standard deviation.
double value(const TableRow& r, size_t col) { return col < r.miou.size() ? r.miou[col] : r.avg; }
double spread(const TableRow& r, size_t col) {
  if (r.n <= 1) return 0.0;
  return col < r.miou_std.size() ? r.miou_std[col] : r.avg_std;
}

// Which cells of a column are bold (see table_markdown).
std::vector<bool> bold_cells(const std::vector<TableRow>& rows, size_t col) {
  std::vector<bool> bold(rows.size(), false);
  if (rows.size() < 2) return bold;
  size_t top = 0;
  for (size_t i = 1; i < rows.size(); ++i)
    if (value(rows[i], col) > value(rows[top], col)) top = i;
  if (!any_means(rows)) {
    for (size_t i = 0; i < rows.size(); ++i) bold[i] = std::fabs(value(rows[i], col) - value(rows[top], col)) < 1e-9;
    return bold;
  }
  bool clear = true;
  for (size_t i = 0; i < rows.size(); ++i)
    if (i != top)
      clear = clear && value(rows[top], col) - value(rows[i], col) > spread(rows[top], col) + spread(rows[i], col);
  bold[top] = clear;
  return bold;
}
}  // namespace

TableRow mean_row(const std::vector<TableRow>& runs) {
  COMAC_CHECK(!runs.empty(), "table: a row without runs");
  if (runs.size() == 1) return runs.front();
  const TableRow& first = runs.front();
  for (const TableRow& r : runs)
    COMAC_CHECK(r.sequences == first.sequences && r.curve.size() == first.curve.size(), "table: the runs of row '",
                first.label, "' cover other sequences or frames (", r.sequences.size(), " sequences, ", r.curve.size(),
                " frames against ", first.sequences.size(), " and ", first.curve.size(), ")");
  const double n = static_cast<double>(runs.size());
  auto mean_sd = [&](auto get, double& mean, double& sd) {
    mean = 0;
    for (const TableRow& r : runs) mean += get(r);
    mean /= n;
    double ss = 0;
    for (const TableRow& r : runs) ss += (get(r) - mean) * (get(r) - mean);
    sd = std::sqrt(ss / (n - 1));
  };
  TableRow m = first;
  m.n = static_cast<int64_t>(runs.size());
  m.miou_std.assign(first.miou.size(), 0.0);
  for (size_t i = 0; i < first.miou.size(); ++i)
    mean_sd([i](const TableRow& r) { return r.miou[i]; }, m.miou[i], m.miou_std[i]);
  mean_sd([](const TableRow& r) { return r.avg; }, m.avg, m.avg_std);
  double unused = 0;
  mean_sd([](const TableRow& r) { return r.ms_per_frame; }, m.ms_per_frame, unused);
  mean_sd([](const TableRow& r) { return r.peak_mb; }, m.peak_mb, unused);
  for (size_t f = 0; f < first.curve.size(); ++f) {  // frames without a score (NaN) in every run stay NaN
    double sum = 0;
    int count = 0;
    for (const TableRow& r : runs)
      if (!std::isnan(r.curve[f])) sum += r.curve[f], ++count;
    m.curve[f] = count ? sum / count : NAN;
  }
  return m;
}

std::string table_markdown(const std::vector<TableRow>& rows, const std::string& caption) {
  if (rows.empty()) return "";
  const auto& seqs = rows.front().sequences;
  const size_t n = seqs.size();
  for (auto& r : rows)
    COMAC_CHECK(r.sequences == seqs, "table: row '", r.label, "' has other sequences than '", rows.front().label, "'");
  std::vector<std::vector<bool>> bold;
  for (size_t c = 0; c <= n; ++c) bold.push_back(bold_cells(rows, c));
  std::vector<std::string> header = {"Method", "Type"};
  header.insert(header.end(), seqs.begin(), seqs.end());
  for (const char* h : {"Avg", "ms/frame", "peak MB"}) header.push_back(h);
  std::vector<std::vector<std::string>> cells;
  for (size_t k = 0; k < rows.size(); ++k) {
    const TableRow& r = rows[k];
    std::vector<std::string> row = {r.label + (r.beyond_paper ? kBeyondPaperMark : ""), r.type};
    for (size_t col = 0; col <= n; ++col) {
      std::string v = f1(value(r, col));
      if (r.n > 1) v += " ± " + f1(spread(r, col));
      row.push_back(bold[col][k] ? "**" + v + "**" : v);
    }
    row.push_back(f1(r.ms_per_frame));
    row.push_back(f1(r.peak_mb));
    cells.push_back(std::move(row));
  }
  std::string t = (caption.empty() ? "" : caption + "\n\n") + markdown_table(header, cells);
  for (const TableRow& r : rows)
    if (r.beyond_paper) return t + "\n" + kBeyondPaperLegend + "\n";
  return t;
}

std::string table_csv(const std::vector<TableRow>& rows) {
  if (rows.empty()) return "";
  // Rows of several runs add a standard deviation after each value, and the run count.
  const bool sd = any_means(rows);
  bool beyond = false;
  for (const TableRow& r : rows) beyond = beyond || r.beyond_paper;
  std::string t = "method,type";
  for (auto& s : rows.front().sequences) t += "," + s + (sd ? "," + s + "_std" : "");
  t += sd ? ",avg,avg_std,n,ms_per_frame,peak_mb" : ",avg,ms_per_frame,peak_mb";
  t += beyond ? ",beyond_paper\n" : "\n";
  for (auto& r : rows) {
    t += r.label + "," + r.type;
    for (size_t c = 0; c <= r.miou.size(); ++c) t += "," + f1(value(r, c)) + (sd ? "," + fixed(spread(r, c), 2) : "");
    if (sd) t += "," + std::to_string(r.n);
    t += "," + f1(r.ms_per_frame) + "," + f1(r.peak_mb) + (beyond ? (r.beyond_paper ? ",1" : ",0") : "") + "\n";
  }
  return t;
}

json::Value table_json(const std::vector<TableRow>& rows) {
  json::Value a = json::Value::array();
  for (auto& r : rows) {
    json::Value v = json::Value::object();
    v["method"] = r.label;
    v["type"] = r.type;
    if (r.beyond_paper) v["beyond_paper"] = true;
    json::Value m = json::Value::object();
    for (size_t i = 0; i < r.sequences.size(); ++i) m[r.sequences[i]] = r.miou[i];
    v["miou"] = m;
    v["avg"] = r.avg;
    if (r.n > 1) {
      json::Value sd = json::Value::object();
      for (size_t i = 0; i < r.sequences.size(); ++i) sd[r.sequences[i]] = r.miou_std[i];
      v["miou_std"] = sd;
      v["avg_std"] = r.avg_std;
      v["n"] = r.n;
    }
    v["ms_per_frame"] = r.ms_per_frame;
    v["peak_mb"] = r.peak_mb;
    a.push_back(v);
  }
  return a;
}

}  // namespace comac::eval
