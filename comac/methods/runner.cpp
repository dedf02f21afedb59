#include "comac/methods/runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "autograd/tape.h"

namespace comac::methods {

namespace {
std::string pct(double v) {
  char b[16];
  std::snprintf(b, sizeof b, "%.1f", 100.0 * v);
  return b;
}
double avg_miou(const std::vector<eval::SequenceScores>& s) {
  double t = 0;
  for (auto& x : s) t += x.scores.cxm.miou();
  return s.empty() ? 0.0 : t / s.size();
}
}  // namespace

RunResult run_method(Method& method, data::Stream& stream, const RunOptions& opt) {
  RunResult res;
  res.method = method.name();
  res.settings = method.settings();
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t total = stream.total_frames();
  data::Frame f;
  int64_t in_seq = 0;
  double seq_ms = 0;
  auto finish_sequence = [&]() {
    if (res.sequences.empty()) return;
    if (opt.progress) {
      RunProgress p;
      p.sequence = res.sequences.back().name;
      p.frame_in_sequence = in_seq;
      p.sequence_frames = in_seq;
      p.frames_done = res.frames;
      p.total_frames = total;
      p.running_miou = res.sequences.back().scores.cxm.miou();
      p.ms_per_frame = in_seq ? seq_ms / in_seq : 0;
      p.sequence_done = true;
      opt.progress(p);
    }
    if (opt.e_test) {
      // Re-score the finished sequence with the weights reached at its end.
      data::StreamOptions so;
      so.sequence = res.sequences.back().name;
      data::StreamConfig cfg = stream.config();
      data::Stream again(cfg, so);
      eval::SequenceScores es;
      es.name = res.sequences.back().name;
      data::Frame g;
      while (again.next(g)) {
        FrameResult fr = method.predict(g);
        eval::score_frame(es.scores, fr.prob2d, fr.prob3d, g.labels);
        es.frames++;
      }
      res.e_test.push_back(es);
    }
  };
  while (stream.next(f)) {
    if (res.sequences.empty() || res.sequences.back().name != f.sequence) {
      finish_sequence();
      res.sequences.emplace_back();
      res.sequences.back().name = f.sequence;
      in_seq = 0;
      seq_ms = 0;
    }
    const auto tf = std::chrono::steady_clock::now();
    FrameResult fr = method.step(f);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tf).count();
    ag::tape().reset();
    if (opt.on_frame) opt.on_frame(f, fr);
    eval::SequenceScores& sc = res.sequences.back();
    eval::score_frame(sc.scores, fr.prob2d, fr.prob3d, f.labels);
    if (fr.pseudo_label.defined() && fr.pseudo_label.numel() == f.labels.numel()) {
      // Points the method left without a pseudo-label (-100: filtered out) stay out of its confusion.
      IntTensor kept = f.labels.clone();
      for (int64_t i = 0; i < kept.numel(); ++i)
        if (fr.pseudo_label[i] == data::kIgnore) kept[i] = data::kIgnore;
      sc.scores.cpl.add(fr.pseudo_label.data(), kept.data(), kept.numel());
    }
    eval::ModalityScores one;
    eval::score_frame(one, fr.prob2d, fr.prob3d, f.labels);
    res.frame_miou.push_back(one.cxm.total() ? one.cxm.miou(eval::EmptyClass::Skip) : NAN);
    res.frame_sequence.push_back(f.sequence);
    sc.frames++;
    sc.points += f.num_points();
    res.frames++;
    in_seq++;
    seq_ms += ms;
    if (opt.progress) {
      RunProgress p;
      p.sequence = f.sequence;
      p.frame_in_sequence = in_seq;
      p.sequence_frames = stream.current_sequence().frames;
      p.frames_done = res.frames;
      p.total_frames = total;
      p.running_miou = sc.scores.cxm.miou();
      p.ms_per_frame = seq_ms / in_seq;
      opt.progress(p);
    }
  }
  finish_sequence();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.ms_per_frame = res.frames ? 1000.0 * res.seconds / res.frames : 0;
  res.timer = method.timer();
  res.skipped_updates = method.skipped_updates();
  res.peak_rss_bytes = peak_resident_bytes();
  return res;
}

std::string table1_markdown(const std::vector<RunResult>& rows, bool bold_best) {
  if (rows.empty()) return "";
  const auto& seqs = rows.front().sequences;
  std::string t = "| Method |";
  for (auto& s : seqs) t += " " + s.name + " |";
  t += " Avg | ms/frame |\n|---|";
  for (size_t i = 0; i < seqs.size() + 2; ++i) t += "---|";
  t += "\n";
  std::vector<double> best(seqs.size() + 1, -1.0);
  for (auto& r : rows) {
    for (size_t i = 0; i < seqs.size() && i < r.sequences.size(); ++i)
      best[i] = std::max(best[i], r.sequences[i].scores.cxm.miou());
    best[seqs.size()] = std::max(best[seqs.size()], avg_miou(r.sequences));
  }
  auto cell = [&](double v, size_t col) {
    std::string s = pct(v);
    return bold_best && rows.size() > 1 && std::fabs(v - best[col]) < 1e-12 ? "**" + s + "**" : s;
  };
  for (auto& r : rows) {
    t += "| " + r.method + " |";
    for (size_t i = 0; i < seqs.size(); ++i)
      t += " " + (i < r.sequences.size() ? cell(r.sequences[i].scores.cxm.miou(), i) : std::string("-")) + " |";
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.1f", r.ms_per_frame);
    t += " " + cell(avg_miou(r.sequences), seqs.size()) + " | " + ms + " |\n";
  }
  return t;
}

std::string table1_csv(const std::vector<RunResult>& rows) {
  if (rows.empty()) return "";
  std::string t = "method";
  for (auto& s : rows.front().sequences) t += "," + s.name;
  t += ",avg,ms_per_frame\n";
  for (auto& r : rows) {
    t += r.method;
    for (auto& s : r.sequences) t += "," + pct(s.scores.cxm.miou());
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.2f", r.ms_per_frame);
    t += "," + pct(avg_miou(r.sequences)) + "," + ms + "\n";
  }
  return t;
}

json::Value run_json(const RunResult& r, const data::ClassSet& classes) {
  json::Value v = eval::scores_json(r.sequences, classes);
  v["method"] = r.method;
  v["settings"] = r.settings;
  v["frames"] = r.frames;
  v["seconds"] = r.seconds;
  v["ms_per_frame"] = r.ms_per_frame;
  v["skipped_updates"] = r.skipped_updates;
  v["peak_rss_bytes"] = r.peak_rss_bytes;
  json::Value st = json::Value::object();
  for (int i = 0; i < r.timer.size(); ++i)
    st[r.timer.stage(i).name] = r.frames ? r.timer.stage(i).total_ms / r.frames : 0.0;
  v["ms_per_frame_by_stage"] = st;
  json::Value curve = json::Value::array();
  for (double x : r.frame_miou) curve.push_back(std::isnan(x) ? json::Value() : json::Value(100.0 * x));
  v["frame_miou"] = curve;
  if (!r.e_test.empty()) v["e_test"] = eval::scores_json(r.e_test, classes);
  return v;
}

std::string cost_table_markdown(const RunResult& r) {
  std::string t = "| stage | ms/frame | share |\n|---|---|---|\n";
  const double total = r.timer.total_ms();
  for (int i = 0; i < r.timer.size(); ++i) {
    const auto& s = r.timer.stage(i);
    char b[128];
    std::snprintf(b, sizeof b, "| %s | %.2f | %.0f%% |\n", s.name, r.frames ? s.total_ms / r.frames : 0.0,
                  total > 0 ? 100.0 * s.total_ms / total : 0.0);
    t += b;
  }
  char b[160];
  std::snprintf(b, sizeof b, "| **all (wall clock)** | %.2f | |\n", r.ms_per_frame);
  t += b;
  return t;
}

}  // namespace comac::methods
