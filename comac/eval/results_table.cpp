#include "comac/eval/results_table.h"

#include <cmath>
#include <cstdio>

#include "tensor/error.h"

namespace comac::eval {

std::string method_type(const std::string& m) {
  if (m == "source") return "";
  if (m == "pslabel" || m == "tent" || m == "lame") return "TTA";
  if (m == "xmuda_pl" || m == "mmtta") return "MM-TTA";
  if (m == "cotta" || m == "eata" || m == "eta") return "CTTA";
  if (m == "mmtta_rs" || m == "comac") return "MM-CTTA";
  return "";
}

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
std::string f1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
}  // namespace

std::string table_markdown(const std::vector<TableRow>& rows, const std::string& caption) {
  if (rows.empty()) return "";
  const auto& seqs = rows.front().sequences;
  const size_t n = seqs.size();
  std::vector<double> best(n + 1, -1e30);
  for (auto& r : rows) {
    COMAC_CHECK(r.sequences == seqs, "table: row '", r.label, "' has other sequences than '", rows.front().label, "'");
    for (size_t i = 0; i < n; ++i) best[i] = std::max(best[i], r.miou[i]);
    best[n] = std::max(best[n], r.avg);
  }
  std::string t;
  if (!caption.empty()) t += caption + "\n\n";
  t += "| Method | Type |";
  for (auto& s : seqs) t += " " + s + " |";
  t += " Avg | ms/frame | peak MB |\n|---|---|";
  for (size_t i = 0; i < n + 3; ++i) t += "---|";
  t += "\n";
  auto cell = [&](double v, size_t col) {
    return std::fabs(v - best[col]) < 1e-9 && rows.size() > 1 ? "**" + f1(v) + "**" : f1(v);
  };
  for (auto& r : rows) {
    t += "| " + r.label + " | " + r.type + " |";
    for (size_t i = 0; i < n; ++i) t += " " + cell(r.miou[i], i) + " |";
    t += " " + cell(r.avg, n) + " | " + f1(r.ms_per_frame) + " | " + f1(r.peak_mb) + " |\n";
  }
  return t;
}

std::string table_csv(const std::vector<TableRow>& rows) {
  if (rows.empty()) return "";
  std::string t = "method,type";
  for (auto& s : rows.front().sequences) t += "," + s;
  t += ",avg,ms_per_frame,peak_mb\n";
  for (auto& r : rows) {
    t += r.label + "," + r.type;
    for (double v : r.miou) t += "," + f1(v);
    t += "," + f1(r.avg) + "," + f1(r.ms_per_frame) + "," + f1(r.peak_mb) + "\n";
  }
  return t;
}

json::Value table_json(const std::vector<TableRow>& rows) {
  json::Value a = json::Value::array();
  for (auto& r : rows) {
    json::Value v = json::Value::object();
    v["method"] = r.label;
    v["type"] = r.type;
    json::Value m = json::Value::object();
    for (size_t i = 0; i < r.sequences.size(); ++i) m[r.sequences[i]] = r.miou[i];
    v["miou"] = m;
    v["avg"] = r.avg;
    v["ms_per_frame"] = r.ms_per_frame;
    v["peak_mb"] = r.peak_mb;
    a.push_back(v);
  }
  return a;
}

}  // namespace comac::eval
