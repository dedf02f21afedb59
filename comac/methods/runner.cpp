#include "comac/methods/runner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <filesystem>

#include "autograd/tape.h"
#include "tensor/storage.h"

namespace comac::methods {

namespace {
const char* kState = "state.ckpt";
const char* kPrevState = "state.prev.ckpt";

void put_scores(ag::Checkpoint& ck, const std::string& p, const std::vector<eval::SequenceScores>& seqs) {
  json::Value names = json::Value::array();
  for (auto& s : seqs) names.push_back(s.name);
  ck.set_meta(p + ".names", names.dump(-1));
  const int64_t S = static_cast<int64_t>(seqs.size());
  const int64_t KK = seqs.empty() ? 0 : static_cast<int64_t>(seqs[0].scores.c2d.counts().size());
  LongTensor stats = LongTensor::empty({S, 2}), conf = LongTensor::empty({S, 4, KK});
  for (int64_t i = 0; i < S; ++i) {
    stats[2 * i] = seqs[i].frames;
    stats[2 * i + 1] = seqs[i].points;
    const eval::Confusion* cs[4] = {&seqs[i].scores.c2d, &seqs[i].scores.c3d, &seqs[i].scores.cxm,
                                    &seqs[i].scores.cpl};
    for (int m = 0; m < 4; ++m)
      for (int64_t j = 0; j < KK; ++j) conf[(i * 4 + m) * KK + j] = cs[m]->counts()[j];
  }
  ck.put_long(p + ".stats", stats);
  ck.put_long(p + ".confusion", conf);
}

std::vector<eval::SequenceScores> get_scores(const ag::Checkpoint& ck, const std::string& p) {
  json::Value names = json::parse(ck.meta(p + ".names"), ck.source() + " (" + p + ".names)");
  const LongTensor& stats = ck.get_long(p + ".stats");
  const LongTensor& conf = ck.get_long(p + ".confusion");
  std::vector<eval::SequenceScores> out;
  for (size_t i = 0; i < names.size(); ++i) {
    eval::SequenceScores s;
    s.name = names[i].as_string("sequence name");
    s.frames = stats[2 * i];
    s.points = stats[2 * i + 1];
    const int64_t KK = conf.size(2);
    eval::Confusion* cs[4] = {&s.scores.c2d, &s.scores.c3d, &s.scores.cxm, &s.scores.cpl};
    for (int m = 0; m < 4; ++m) {
      std::vector<int64_t> c(static_cast<size_t>(KK));
      for (int64_t j = 0; j < KK; ++j) c[j] = conf[(i * 4 + m) * KK + j];
      cs[m]->set_counts(c);
    }
    out.push_back(s);
  }
  return out;
}

void save_state(const RunOptions& opt, const RunResult& res, const Method& method, int64_t in_seq, double elapsed,
                int64_t collapse_run) {
  ag::Checkpoint ck;
  ck.set_meta("run.identity", opt.identity.dump(-1));
  put_scores(ck, "run.iscores", res.sequences);
  put_scores(ck, "run.escores", res.e_test);
  LongTensor counters = LongTensor::empty({3 + static_cast<int64_t>(res.resets.size())});
  counters[0] = res.frames;
  counters[1] = in_seq;
  counters[2] = collapse_run;
  for (size_t i = 0; i < res.resets.size(); ++i) counters[3 + i] = res.resets[i];
  ck.put_long("run.counters", counters);
  // The curve as raw double bits: a resumed run's results equal an uninterrupted one's exactly.
  LongTensor curve = LongTensor::empty({static_cast<int64_t>(res.frame_miou.size())});
  LongTensor curve_seq = LongTensor::empty({static_cast<int64_t>(res.frame_sequence.size())});
  if (!res.frame_miou.empty()) std::memcpy(curve.data(), res.frame_miou.data(), 8 * res.frame_miou.size());
  for (size_t i = 0; i < res.frame_sequence.size(); ++i) curve_seq[i] = res.frame_sequence[i];
  ck.put_long("run.curve", curve);
  ck.put_long("run.curve_sequence", curve_seq);
  Tensor secs = Tensor::full({1}, static_cast<float>(elapsed));
  ck.put("run.seconds", secs);
  method.save_state(ck);
  // New state complete and synced before the old one moves aside: a kill at any point leaves
  // either the new state or the previous one intact.
  const std::string dir = opt.state_dir, cur = dir + "/" + kState, prev = dir + "/" + kPrevState;
  const std::string tmp = dir + "/state.next.ckpt";
  ck.save(tmp);
  if (std::filesystem::exists(cur)) std::filesystem::rename(cur, prev);
  std::filesystem::rename(tmp, cur);
}

// Loads the newest readable state; returns false when there is none.
bool load_state(const RunOptions& opt, RunResult& res, Method& method, int64_t& in_seq, double& elapsed,
                int64_t& collapse_run) {
  const std::string dir = opt.state_dir;
  for (const char* name : {kState, "state.next.ckpt", kPrevState}) {
    const std::string path = dir + "/" + name;
    if (!std::filesystem::exists(path)) continue;
    ag::Checkpoint ck;
    try {
      ck = ag::Checkpoint::load(path);
    } catch (const Error& e) {
      // Set aside, so that the next write keeps the good previous state as the fallback.
      const std::string bad = dir + "/state.bad.ckpt";
      std::filesystem::rename(path, bad);
      if (opt.log)
        opt.log(str("state ", path, " is unusable (", e.what(), "); moved to ", bad, ", trying the previous one"));
      continue;
    }
    const std::string stored = ck.meta("run.identity"), wanted = opt.identity.dump(-1);
    COMAC_CHECK(stored == wanted, "state ", path, " belongs to another run:\n  stored: ", stored, "\n  this:   ",
                wanted, "\nremove the folder or choose another --state");
    res.sequences = get_scores(ck, "run.iscores");
    res.e_test = get_scores(ck, "run.escores");
    const LongTensor& counters = ck.get_long("run.counters");
    res.frames = counters[0];
    in_seq = counters[1];
    collapse_run = counters[2];
    for (int64_t i = 3; i < counters.numel(); ++i) res.resets.push_back(counters[i]);
    const LongTensor& curve = ck.get_long("run.curve");
    const LongTensor& cs = ck.get_long("run.curve_sequence");
    for (int64_t i = 0; i < curve.numel(); ++i) {
      double v;
      std::memcpy(&v, curve.data() + i, 8);
      res.frame_miou.push_back(v);
      res.frame_sequence.push_back(static_cast<int32_t>(cs[i]));
    }
    elapsed = ck.get("run.seconds")[0];
    method.load_state(ck);
    res.resumed_at = res.frames;
    if (opt.log) opt.log(str("resumed from ", path, " after ", res.frames, " frames"));
    return true;
  }
  return false;
}
}  // namespace

namespace {
// The class histogram of a frame's xM prediction: the top class's share and the normalised
// entropy (0: one class, 1: uniform).
struct ClassSpread {
  double top = 0, entropy = 1;
  int64_t points = 0;
};
ClassSpread class_spread(const FrameResult& fr) {
  ClassSpread c;
  const Tensor& a = fr.prob2d.defined() ? fr.prob2d : fr.prob3d;
  if (!a.defined() || a.dim() != 2 || a.size(0) == 0) return c;
  const int64_t n = a.size(0), K = a.size(1);
  int64_t hist[64] = {0};
  if (K > 64) return c;
  for (int64_t i = 0; i < n; ++i) {
    int64_t best = 0;
    float bv = -1;
    for (int64_t k = 0; k < K; ++k) {
      float v = a[i * K + k] + (fr.prob2d.defined() && fr.prob3d.defined() ? fr.prob3d[i * K + k] : 0.0f);
      if (v > bv) bv = v, best = k;
    }
    hist[best]++;
  }
  double h = 0;
  int64_t top = 0;
  for (int64_t k = 0; k < K; ++k) {
    top = std::max(top, hist[k]);
    if (hist[k]) {
      const double p = static_cast<double>(hist[k]) / n;
      h -= p * std::log(p);
    }
  }
  c.points = n;
  c.top = static_cast<double>(top) / n;
  c.entropy = K > 1 ? h / std::log(static_cast<double>(K)) : 0.0;
  return c;
}

RunResult run_impl(Method* method_in, std::unique_ptr<Method>* owner, data::Stream& stream, const RunOptions& opt);
}  // namespace

RunResult run_method(Method& method, data::Stream& stream, const RunOptions& opt) {
  RunOptions o = opt;
  o.rebuild = nullptr;  // nothing owns the method: it cannot be replaced
  return run_impl(&method, nullptr, stream, o);
}

RunResult run_method(std::unique_ptr<Method>& method, data::Stream& stream, const RunOptions& opt) {
  return run_impl(method.get(), &method, stream, opt);
}

namespace {
RunResult run_impl(Method* method_in, std::unique_ptr<Method>* owner, data::Stream& stream, const RunOptions& opt) {
  Method* cur = method_in;
  RunResult res;
  res.method = cur->name();
  res.settings = cur->settings();
  const int64_t total = stream.total_frames();
  res.frame_miou.reserve(static_cast<size_t>(total));
  res.frame_entropy.reserve(static_cast<size_t>(total));
  res.frame_sequence.reserve(static_cast<size_t>(total));
  data::Frame f;
  int64_t in_seq = 0;
  double seq_ms = 0, elapsed_before = 0;
  int64_t collapse_run = 0;  // consecutive collapsed frames
  const bool guard = opt.rebuild && opt.collapse_frames > 0;
  if (!opt.state_dir.empty()) {
    std::filesystem::create_directories(opt.state_dir);
    if (load_state(opt, res, *cur, in_seq, elapsed_before, collapse_run)) stream.seek(res.frames);
  }
  StageTimer earlier;  // stage times of methods replaced by the collapse guard
  const auto t0 = std::chrono::steady_clock::now();
  eval::ModalityScores one;  // this frame's scores, reused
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
        FrameResult fr = cur->predict(g);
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
    StoragePool::global().begin_frame();
    const auto tf = std::chrono::steady_clock::now();
    FrameResult fr = cur->step(f);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tf).count();
    ag::tape().reset();
    StoragePool::global().end_frame();  // measures the frame, keeps headroom (tensor/storage.h)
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
    one.c2d.clear();
    one.c3d.clear();
    one.cxm.clear();
    eval::score_frame(one, fr.prob2d, fr.prob3d, f.labels);
    res.frame_miou.push_back(one.cxm.total() ? one.cxm.miou(eval::EmptyClass::Skip) : NAN);
    res.frame_sequence.push_back(static_cast<int32_t>(res.sequences.size() - 1));
    const ClassSpread spread = class_spread(fr);
    res.frame_entropy.push_back(spread.entropy);
    sc.frames++;
    sc.points += f.num_points();
    res.frames++;
    in_seq++;
    seq_ms += ms;
    if (guard && spread.points >= opt.collapse_min_points) {
      collapse_run = spread.top >= opt.collapse_fraction ? collapse_run + 1 : 0;
      if (collapse_run >= opt.collapse_frames) {
        if (opt.log)
          opt.log(str("collapse guard: one class took >= ", 100 * opt.collapse_fraction, "% of the points for ",
                      collapse_run, " frames; resetting ", cur->name(), " to the source model after frame ",
                      res.frames));
        earlier.merge(cur->timer());
        res.skipped_updates += cur->skipped_updates();
        *owner = opt.rebuild();
        cur = owner->get();
        res.resets.push_back(res.frames);
        collapse_run = 0;
      }
    }
    if (!opt.state_dir.empty() && opt.state_every > 0 && res.frames % opt.state_every == 0)
      save_state(opt, res, *cur, in_seq,
                 elapsed_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                 collapse_run);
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
  res.seconds = elapsed_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.ms_per_frame = res.frames ? 1000.0 * res.seconds / res.frames : 0;
  res.timer = earlier;
  res.timer.merge(cur->timer());
  res.skipped_updates += cur->skipped_updates();
  res.peak_rss_bytes = peak_resident_bytes();
  return res;
}
}  // namespace

json::Value run_json(const RunResult& r, const data::ClassSet& classes) {
  json::Value v = eval::scores_json(r.sequences, classes);
  v["method"] = r.method;
  v["settings"] = r.settings;
  v["frames"] = r.frames;
  v["seconds"] = r.seconds;
  v["ms_per_frame"] = r.ms_per_frame;
  v["skipped_updates"] = r.skipped_updates;
  v["peak_rss_bytes"] = r.peak_rss_bytes;
  json::Value resets = json::Value::array();
  for (int64_t x : r.resets) resets.push_back(x);
  v["collapse_resets"] = resets;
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
  // Shares of the wall-clock frame: stages may overlap (the 2D and 3D teachers side by side,
  // the kernel maps inside the 3D stages), so they need not add up to 100%.
  std::string t = "| stage | ms/frame | share of the frame |\n|---|---|---|\n";
  const double total = r.ms_per_frame * static_cast<double>(r.frames);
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
