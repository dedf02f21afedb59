// comac soak: a long adaptation run that checks what a device in a car needs for days —
// resident memory flat after warm-up, no heap allocation in the steady-state frame loop,
// ms/frame flat. What keeps memory flat when a later domain brings larger frames than the
// warm-up saw is the tensor pool's headroom (tensor/storage.h). One pass of the benchmark
// stream (a lap) is rendered once and replayed in a loop (domains keep changing), so the
// simulator's scene builds stay out of the measured loop. The warm-up is one lap by default:
// a device's steady state is what follows its first pass through every domain, once the pool
// and the scratch arenas have met the lap's largest frame (with 100 frames the measured window
// began before it, and at two threads its first touch counted as growth). The exit status is
// the verdict: 0 when every check passes, 1 otherwise.
// Beyond the paper, opt-in: --reset-every (RDumb's fixed period) and --drift-guard run here as in
// comac adapt; a reset rebuilds the method, and what the rebuild allocates is counted apart
// from the steady loop's allocations (which must still be none).
#include <chrono>
#include <cmath>
#include <cstdio>

#include "autograd/tape.h"
#include "comac/version.h"
#include "comac/cli/adapt_common.h"
#include "comac/cli/args.h"
#include "comac/cli/options.h"
#include "comac/cli/run_args.h"
#include "comac/cli/soak_plot.h"
#include "comac/eval/segment_eval.h"
#include "comac/methods/method.h"
#include "comac/methods/runner/drift_guard.h"
#include "comac/methods/runner/periodic_reset.h"
#include "comac/methods/run_settings.h"
#include "tensor/alloc_counter.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

namespace comac::cli {

int cmd_soak(int argc, char** argv) {
  Args args = command_args("soak", "long adaptation run: memory, allocations and ms/frame must stay flat");
  if (!args.parse(argc, argv)) return 0;
  if (args.has("plot")) {
    plot_soaks(args.get_list("plot"), args.get("png"));
    return 0;
  }
  const methods::RunOptions guards = read_run_args(args, "soak").options;  // --reset-every, --drift-guard
  StoragePool::global().set_headroom(args.get_double("headroom"));
  const std::string ckpt = args.get("ckpt").empty() ? committed_checkpoint("embedded") : args.get("ckpt");
  models::SourceModel src = load_source_for_adapt(ckpt);
  src.preset.adapt = methods::resolve_run_settings(src.preset.adapt, args.get("set"), "--set", {args.get("method")});
  data::Stream stream = target_stream(src.preset, args.get("bench"), false, 0);
  std::vector<data::Frame> frames;
  data::Frame f;
  while (stream.next(f)) frames.push_back(f);
  COMAC_CHECK(!frames.empty(), "comac soak: the stream has no frames");
  const int64_t lap = static_cast<int64_t>(frames.size());
  const int64_t total = args.get("laps").empty() ? args.get_int("frames") : args.get_int("laps") * lap;
  const int64_t warmup = args.get("warmup") == "lap" ? lap : args.get_int("warmup");
  const int64_t window = args.get_int("window");
  COMAC_CHECK(total > warmup && warmup >= 1 && window >= 1, "comac soak: need frames (", total, ") > warmup (", warmup,
              ") >= 1 and window (", window, ") >= 1");
  const std::string name = args.get("method");
  const json::Value settings = models::method_adapt_settings(src.preset, name);
  // Seeds as comac adapt's runs take them: 1, and a new one for each rebuild.
  int64_t rebuilds = 0;
  auto build = [&](uint64_t seed) { return methods::make_method(name, src, settings, seed); };
  std::unique_ptr<methods::Method> m = build(1);
  methods::DriftWatch drift(guards.drift, [&]() { return build(1); });
  const std::string drift_text = args.get("drift-guard");
  std::printf("comac soak: %s, %lld frames replaying %zu frames of %s, warm-up %lld frames, %d threads%s%s\n",
              name.c_str(), (long long)total, frames.size(), args.get("bench").c_str(), (long long)warmup, num_threads(),
              guards.reset_every > 0 ? str(", reset every ", guards.reset_every, " frames (beyond the paper)").c_str() : "",
              drift.on() ? str(", drift guard ", drift_text, " (beyond the paper)").c_str() : "");

  eval::ModalityScores scores, in_window;
  int64_t rss_warm = 0, news_warm = 0, blocks_warm = 0, rss_max = 0;
  // The loop itself must not allocate: every series is reserved for the whole run.
  std::vector<double> window_ms, window_miou, running_miou;
  window_ms.reserve(static_cast<size_t>(total / window + 1));
  window_miou.reserve(window_ms.capacity());
  running_miou.reserve(window_ms.capacity());
  methods::RunResult signals;  // the drift guard's per-frame signals
  signals.drift_agreement.reserve(drift.on() ? static_cast<size_t>(total) : 0);
  signals.drift_ema.reserve(signals.drift_agreement.capacity());
  signals.frame_confidence.reserve(signals.drift_agreement.capacity());
  StageTimer check_timer;
  // Resets (and what their rebuilds and the rebuilt method's first two frames allocate after warm-up:
  // not the steady loop's).
  std::vector<int64_t> resets;
  int64_t news_in_resets = 0, blocks_in_resets = 0;
  std::vector<int64_t> new_block_frames;  // the first frames after warm-up that took a block
  new_block_frames.reserve(32);
  uint64_t os_last = 0, slabs_warm = 0, reservations_warm = 0;
  double acc_ms = 0;
  for (int64_t i = 0; i < total; ++i) {
    const data::Frame& fr = frames[static_cast<size_t>(i) % frames.size()];
    const auto t0 = std::chrono::steady_clock::now();
    // A method makes what it keeps on its first two frames (CoMAC: 3 operator new on each of
    // the run's first two, 2 on a rebuilt one's second): a rebuilt method's are its reset's.
    const bool after_reset = !resets.empty() && i - resets.back() < 2;
    const int64_t news_frame0 = new_calls();
    const uint64_t blocks_frame0 = StoragePool::global().stats().os_allocations;
    StoragePool::global().begin_frame();
    methods::FrameResult r = m->step(fr);
    ag::tape().reset();
    StoragePool::global().end_frame();  // measures the frame, keeps headroom (tensor/storage.h)
    eval::score_frame(scores, r.prob2d, r.prob3d, fr.labels);
    eval::score_frame(in_window, r.prob2d, r.prob3d, fr.labels);
    if (after_reset && i + 1 > warmup) {
      news_in_resets += new_calls() - news_frame0;
      blocks_in_resets += static_cast<int64_t>(StoragePool::global().stats().os_allocations - blocks_frame0);
    }
    const bool drifted = drift.frame(fr, r, signals, check_timer);
    if (drifted || methods::periodic_reset_due(guards.reset_every, i + 1, resets)) {
      const int64_t news0 = new_calls();
      const uint64_t blocks0 = StoragePool::global().stats().os_allocations;
      m.reset();  // the old method's tensors go back to the pool before the new one takes its own
      m = build(methods::rebuild_seed(1, ++rebuilds));
      resets.push_back(i + 1);
      drift.guard().restart();
      std::printf("  %s: reset %s to the source model after frame %lld\n",
                  drifted ? "drift guard" : "fixed-period reset", name.c_str(), (long long)(i + 1));
      if (i + 1 > warmup) {
        news_in_resets += new_calls() - news0;
        blocks_in_resets += static_cast<int64_t>(StoragePool::global().stats().os_allocations - blocks0);
      }
      os_last = StoragePool::global().stats().os_allocations;
    }
    acc_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const uint64_t os_now = StoragePool::global().stats().os_allocations;
    if (i + 1 > warmup && os_now != os_last && new_block_frames.size() < new_block_frames.capacity())
      new_block_frames.push_back(i);
    os_last = os_now;
    if (i + 1 == warmup) {
      rss_warm = resident_bytes();
      news_warm = new_calls();
      blocks_warm = static_cast<int64_t>(StoragePool::global().stats().os_allocations);
      slabs_warm = StoragePool::global().stats().slabs;
      reservations_warm = StoragePool::global().stats().reservations;
    }
    if (i + 1 > warmup) rss_max = std::max(rss_max, resident_bytes());
    if ((i + 1) % window == 0) {
      window_ms.push_back(acc_ms / window);
      window_miou.push_back(100 * in_window.cxm.miou());
      running_miou.push_back(100 * scores.cxm.miou());
      for (eval::Confusion* c : {&in_window.c2d, &in_window.c3d, &in_window.cxm, &in_window.cpl}) c->clear();
      acc_ms = 0;
      std::printf("  frames %6lld  %.1f ms/frame  RSS %.1f MB  xM mIoU %.1f (this window %.1f)\n", (long long)(i + 1),
                  window_ms.back(), resident_bytes() / 1048576.0, running_miou.back(), window_miou.back());
      std::fflush(stdout);
    }
  }
  const int64_t news = new_calls() - news_warm - news_in_resets;
  const int64_t blocks = static_cast<int64_t>(StoragePool::global().stats().os_allocations) - blocks_warm -
                         blocks_in_resets;
  const double growth = rss_warm > 0 ? static_cast<double>(rss_max - rss_warm) / rss_warm : 0.0;
  double ms_first = window_ms.size() > 1 ? window_ms[1] : (window_ms.empty() ? 0 : window_ms[0]);
  double ms_last = window_ms.empty() ? 0 : window_ms.back();
  const bool ok_mem = growth < 0.01, ok_alloc = news == 0 && blocks == 0;
  const bool ok_time = ms_first <= 0 || ms_last <= 1.2 * ms_first;
  std::printf("\nRSS after frame %lld: %.1f MB, largest after: %.1f MB (growth %.3f%%, target < 1%%): %s\n",
              (long long)warmup, rss_warm / 1048576.0, rss_max / 1048576.0, 100 * growth, ok_mem ? "ok" : "FAILED");
  std::printf("heap allocations after warm-up: %lld operator new, %lld new storage blocks (target 0): %s\n",
              (long long)news, (long long)blocks, ok_alloc ? "ok" : "FAILED");
  if (!resets.empty())
    std::printf("resets: %zu; after warm-up their rebuilds and the rebuilt method's first two frames took %lld operator "
                "new, %lld new storage blocks (not counted above)\n",
                resets.size(), (long long)news_in_resets, (long long)blocks_in_resets);
  const PoolStats pool = StoragePool::global().stats();
  std::printf("tensor pool: %.1f MB held, largest frame %.1f MB above its start, headroom %.2f, %llu reservations\n",
              pool.bytes_held / 1048576.0, pool.frame_transient / 1048576.0, StoragePool::global().headroom(),
              (unsigned long long)pool.reservations);
  std::printf("ms/frame: %.1f in the second window, %.1f in the last (target: within 20%%): %s\n", ms_first, ms_last,
              ok_time ? "ok" : "FAILED");
  json::Value v = json::Value::object();
  v["method"] = name;
  v["checkpoint"] = ckpt;
  v["frames"] = total;
  v["warmup"] = warmup;
  v["lap_frames"] = lap;
  v["threads"] = static_cast<int64_t>(num_threads());
  v["rss_after_warmup_bytes"] = rss_warm;
  v["rss_max_after_warmup_bytes"] = rss_max;
  v["rss_growth"] = growth;
  v["operator_new_after_warmup"] = news;
  v["storage_blocks_after_warmup"] = blocks;
  v["storage_slabs_after_warmup"] = static_cast<int64_t>(StoragePool::global().stats().slabs - slabs_warm);
  v["storage_reservations_after_warmup"] = static_cast<int64_t>(StoragePool::global().stats().reservations - reservations_warm);
  json::Value nb = json::Value::array();
  for (int64_t x : new_block_frames) nb.push_back(x);
  v["frames_taking_new_blocks"] = nb;
  json::Value w = json::Value::array();
  for (double x : window_ms) w.push_back(x);
  v["ms_per_frame_windows"] = w;
  v["pool_headroom"] = StoragePool::global().headroom();
  v["pool_frame_transient_bytes"] = static_cast<int64_t>(pool.frame_transient);
  v["pool_held_bytes"] = static_cast<int64_t>(pool.bytes_held);
  v["pool_reservations"] = static_cast<int64_t>(pool.reservations);
  v["xm_miou"] = 100 * scores.cxm.miou();
  v["window"] = window;
  json::Value wm = json::Value::array(), rm = json::Value::array();
  for (double x : window_miou) wm.push_back(x);
  for (double x : running_miou) rm.push_back(x);
  v["xm_miou_windows"] = wm;  // each window's frames alone
  v["xm_miou_running"] = rm;  // every frame up to the window's end
  v["reset_every"] = guards.reset_every;
  v["drift_guard"] = drift.on() ? drift_text : std::string("off");
  json::Value rs = json::Value::array();
  for (int64_t x : resets) rs.push_back(x);
  v["resets"] = rs;
  v["operator_new_in_resets"] = news_in_resets;
  v["storage_blocks_in_resets"] = blocks_in_resets;
  if (drift.on()) {
    // The checks only: (frame, agreement, its EMA after the frame).
    json::Value checks = json::Value::array();
    for (size_t k = 0; k < signals.drift_agreement.size(); ++k) {
      if (std::isnan(signals.drift_agreement[k])) continue;
      json::Value c = json::Value::array();
      c.push_back(static_cast<int64_t>(k + 1));
      c.push_back(signals.drift_agreement[k]);
      c.push_back(std::isnan(signals.drift_ema[k]) ? json::Value() : json::Value(signals.drift_ema[k]));
      checks.push_back(c);
    }
    v["drift_checks"] = checks;
    v["drift_level"] = drift.guard().level();
  }
  const bool pass = ok_mem && ok_alloc && ok_time;
  v["pass"] = pass;
  v["build"] = build_json();
  json::write_file(args.get("json").empty() ? "runs/soak.json" : args.get("json"), v);
  std::printf("comac soak: %s\n", pass ? "pass" : "FAILED (exit status 1)");
  return pass ? 0 : 1;
}

}  // namespace comac::cli
