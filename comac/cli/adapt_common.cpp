#include "comac/version.h"
#include "comac/cli/adapt_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "comac/eval/plot.h"
#include "comac/methods/method.h"
#include "tensor/file_io.h"

namespace comac::cli {

std::string command_line(int argc, char** argv, const std::string& prefix) {
  std::string s = prefix;
  for (int i = 0; i < argc; ++i) s += std::string(" ") + argv[i];
  return s;
}

data::Stream target_stream(const models::Preset& p, const std::string& bench, bool reverse, int64_t frames,
                           uint64_t stream_seed) {
  COMAC_CHECK(bench == "s2s" || bench == "s2w", "--bench '", bench, "': adaptation runs on s2s or s2w");
  COMAC_CHECK(bench == p.classes, "--bench ", bench, " needs a source model trained for its classes; this one was "
              "trained for ", p.classes, " (comac pretrain --classes ", bench, ")");
  data::StreamOptions o;
  o.reverse = reverse;
  o.width = p.target_width;
  o.height = p.target_height;
  o.frames = frames > 0 ? frames : p.target_frames_per_sequence;
  o.classes = p.classes;
  data::StreamConfig config = data::builtin_stream(bench, "train");
  COMAC_CHECK(stream_seed >= 1, "--stream-seed ", stream_seed, ": expected 1 (the benchmark's scenes) or more");
  if (stream_seed != 1)
    for (data::SequenceSpec& s : config.sequences) {
      // splitmix64 of (scene seed, stream seed): parts of one trajectory share their seed, so
      // they still share the new scene.
      uint64_t z = s.seed + 0x9e3779b97f4a7c15ull * stream_seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
      s.seed = z ^ (z >> 31);
    }
  return data::Stream(config, o);
}

json::Value read_cost_profile(const std::string& path) {
  const json::Value doc = json::parse_file(path);
  COMAC_CHECK(doc.is_object(), path, ": a cost profile is a JSON object");
  if (!doc.has("results")) return doc;
  json::Value out = json::Value::object();
  for (const json::Value& r : doc.at("results").as_array(path + ": results")) {
    COMAC_CHECK(r.has("realtime"), path, ": result '", r.at("method").as_string(), "' was not run with --realtime");
    out[r.at("method").as_string()] = r.at("realtime").at("measured");
  }
  return out;
}

json::Value read_async_schedules(const std::string& path) {
  const json::Value doc = json::parse_file(path);
  COMAC_CHECK(doc.is_object() && doc.has("results"), path, ": expected the results JSON of an earlier --async run");
  json::Value out = json::Value::object();
  for (const json::Value& r : doc.at("results").as_array(path + ": results")) {
    const std::string method = r.at("method").as_string(path + ": method");
    COMAC_CHECK(r.has("realtime") && r.at("realtime").has("schedule"), path, ": result '", method,
                "' was not run with --async");
    out[method] = r.at("realtime").at("schedule");
  }
  return out;
}

std::vector<eval::TableRow> table_rows(const std::vector<methods::RunResult>& rows, const data::ClassSet& classes) {
  std::vector<eval::TableRow> out;
  const std::vector<std::string> extra = methods::beyond_paper_method_names();
  for (auto& r : rows) {
    out.push_back(eval::row_from_run_json(methods::run_json(r, classes), r.method, eval::method_type(r.method)));
    // Latte is marked as in `comac table` (the paper's methods' rows stay as they were).
    out.back().beyond_paper = std::find(extra.begin(), extra.end(), r.method) != extra.end();
  }
  return out;
}

std::string committed_checkpoint(const std::string& preset_name) {
  return "checkpoints/" + preset_name + "/source.ckpt";
}

std::string default_run_folder(const std::string& preset_name) { return "runs/" + preset_name; }

std::string default_source_checkpoint(const std::string& preset_name) {
  const std::string committed = committed_checkpoint(preset_name);
  return std::filesystem::exists(committed) ? committed : default_run_folder(preset_name) + "/source.ckpt";
}

void write_results(const std::string& dir, const std::string& stem, const std::vector<methods::RunResult>& rows,
                   const data::ClassSet& classes, const json::Value& meta) {
  std::filesystem::create_directories(dir);
  json::Value v = meta;
  json::Value arr = json::Value::array();
  for (auto& r : rows) arr.push_back(methods::run_json(r, classes));
  v["results"] = arr;
  v["build"] = build_json();
  const std::vector<eval::TableRow> table = table_rows(rows, classes);
  comac::write_file_atomic(dir + "/" + stem + ".csv", eval::table_csv(table));
  comac::write_file_atomic(dir + "/" + stem + ".md", eval::table_markdown(table));
  // The JSON last: its presence marks a finished run (comac table skips and collects it).
  json::write_file(dir + "/" + stem + ".json", v);
}

}  // namespace comac::cli

namespace comac::cli {

namespace {
void mark_sequences(eval::LineChart& c, const methods::RunResult& r) {
  const auto& seqs = r.frame_sequence;
  for (size_t i = 0; i < seqs.size(); ++i)
    if (i == 0 || seqs[i] != seqs[i - 1]) c.marks.push_back({static_cast<int64_t>(i), r.sequences[seqs[i]].name});
  c.smooth = std::max<int>(3, static_cast<int>(seqs.size() / 60));
}
}  // namespace

void write_diagnostics_plots(const std::string& path_accuracy, const std::string& path_queues,
                             const methods::RunResult& r) {
  eval::LineChart acc, queues;
  acc.title = r.method + ": accuracy of each label (analysis only) and the frame's xM mIoU";
  acc.y_label = "%";
  queues.title = r.method + ": queues, pseudo-source share (%) and mean age (frames, right scale / 10)";
  queues.y_label = "%";
  eval::Series miou{"xM mIoU", {}, eval::series_colour(0)};
  for (double v : r.frame_miou) miou.values.push_back(std::isnan(v) ? NAN : 100.0 * v);
  acc.series.push_back(miou);
  for (const auto& [name, xs] : r.diagnostics) {
    const bool share = name.size() > 13 && name.compare(name.size() - 12, 12, "source_share") == 0;
    const bool age = name.size() > 4 && name.compare(name.size() - 4, 4, ".age") == 0;
    if (name.rfind("queue_", 0) == 0 && !share && !age) continue;  // the per-class series: JSON only
    eval::Series s{name, {}, {}};
    for (double x : xs) s.values.push_back(std::isnan(x) ? NAN : (age ? x / 10.0 : 100.0 * x));
    eval::LineChart& c = name.rfind("queue_", 0) == 0 ? queues : acc;
    s.colour = eval::series_colour(c.series.size());
    c.series.push_back(s);
  }
  mark_sequences(acc, r);
  mark_sequences(queues, r);
  data::write_png_rgb8(path_accuracy, eval::render_line_chart(acc));
  data::write_png_rgb8(path_queues, eval::render_line_chart(queues));
}

void write_drift_plot(const std::string& path, const methods::RunResult& r) {
  eval::LineChart c;
  c.title = r.method + ": drift guard signals (%), resets marked R (beyond the paper)";
  c.y_label = "%";
  const std::pair<const char*, const std::vector<double>*> series[3] = {
      {"xM mIoU", &r.frame_miou}, {"agreement EMA", &r.drift_ema}, {"confidence", &r.frame_confidence}};
  for (const auto& [name, xs] : series) {
    eval::Series s{name, {}, eval::series_colour(c.series.size())};
    for (double v : *xs) s.values.push_back(std::isnan(v) ? NAN : 100.0 * v);
    c.series.push_back(s);
  }
  for (int64_t f : r.resets) c.marks.push_back({f, "R"});
  c.smooth = std::max<int>(3, static_cast<int>(r.frame_miou.size() / 120));
  data::write_png_rgb8(path, eval::render_line_chart(c));
}

void write_miou_plot(const std::string& path, const std::vector<methods::RunResult>& rows, const std::string& title) {
  eval::LineChart c;
  c.title = title;
  for (size_t i = 0; i < rows.size(); ++i) {
    eval::Series s;
    s.name = rows[i].method;
    for (double v : rows[i].frame_miou) s.values.push_back(std::isnan(v) ? NAN : 100.0 * v);
    s.colour = eval::series_colour(i);
    c.series.push_back(s);
  }
  if (!rows.empty()) mark_sequences(c, rows.front());
  data::write_png_rgb8(path, eval::render_line_chart(c));
}

}  // namespace comac::cli
