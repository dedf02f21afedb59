// comac adapt: adapts the source models over a benchmark stream with one or more methods and
// prints the paper's Table 1 layout (one column per sequence, then Avg), the per-stage cost
// and memory, and writes JSON, CSV and Markdown.
#include <cstdio>
#include <filesystem>

#include "comac/cli/adapt_common.h"
#include "comac/cli/args.h"
#include "comac/cli/options.h"
#include "comac/cli/profile_report.h"
#include "comac/cli/run_args.h"
#include "comac/cli/table_plan.h"
#include "comac/methods/method.h"
#include "comac/methods/run_settings.h"
#include "comac/util/sha256.h"
#include "comac/util/trace.h"
#include "comac/version.h"
#include "tensor/storage.h"
#include "tensor/threads.h"

namespace comac::cli {

int cmd_adapt(int argc, char** argv) {
  Args args = command_args("adapt", "continual test-time adaptation over a benchmark stream, scored one-pass (I-Test)");
  if (!args.parse(argc, argv)) return 0;
  StoragePool::global().set_headroom(args.get_double("headroom"));
  COMAC_CHECK(!args.get("ckpt").empty(), "comac adapt: --ckpt FILE is required");
  const std::string bench = args.get("bench");
  const std::string out = args.get("out").empty() ? "runs/adapt-" + bench : args.get("out");
  const std::string stem = args.get("name").empty() ? bench + (args.flag_set("reverse") ? "-rev" : "") : args.get("name");
  if (args.flag_set("skip-existing") && std::filesystem::exists(out + "/" + stem + ".json")) {
    try {
      json::parse_file(out + "/" + stem + ".json");
      std::printf("comac adapt: %s/%s.json exists already (--skip-existing): nothing to do\n", out.c_str(), stem.c_str());
      return 0;
    } catch (const Error& e) {
      std::printf("comac adapt: %s/%s.json exists but does not read (%s): running again\n", out.c_str(),
                  stem.c_str(), e.what());
    }
  }
  const std::string method_list = args.get("method");
  const std::vector<std::string> method_names = split_list(method_list);
  COMAC_CHECK(args.get("label").empty() || method_names.size() == 1,
              "comac adapt: --label names the row of one method, not of '", method_list, "'");
  const int64_t stream_seed = args.get_int("stream-seed");
  COMAC_CHECK(stream_seed >= 1, "comac adapt: --stream-seed ", stream_seed, ", expected 1 or more");
  RunArgs run = read_run_args(args, "adapt");
  models::SourceModel src = load_source_for_adapt(args.get("ckpt"));
  // Every method's settings and every key of --set checked before the first frame of the first method.
  src.preset.adapt = methods::resolve_run_settings(src.preset.adapt, args.get("set"), "--set", method_names);
  data::Stream stream = target_stream(src.preset, bench, args.flag_set("reverse"), args.get_int("frames"),
                                      static_cast<uint64_t>(stream_seed));
  std::printf("comac adapt: %s on %s%s, %lld sequences x %lld frames, %d threads, build %s\n",
              args.get("method").c_str(), bench.c_str(), args.flag_set("reverse") ? " (reversed)" : "",
              (long long)stream.sequences().size(),
              (long long)(stream.sequences().empty() ? 0 : stream.sequences()[0].frames), num_threads(), build_arch());
  std::printf("adapt settings: %s\n", src.preset.adapt.dump(-1).c_str());
  const double realtime_hz = run.options.realtime_hz;
  const bool async = run.options.async;
  const json::Value &cost_profile = run.cost_profiles, &schedules = run.schedules;
  methods::RunIdentity& id = run.identity;  // the state's and the results file's
  id.label = args.get("label").empty() && method_names.size() == 1 ? method_names[0] : args.get("label");
  id.checkpoint = args.get("ckpt");
  id.bench = bench;
  id.reverse = args.flag_set("reverse");
  id.frames = args.get_int("frames");
  id.seed = args.get_int("seed");
  id.stream_seed = stream_seed;
  id.set = args.get("set");
  id.adapt = src.preset.adapt;
  id.realtime = realtime_label(realtime_hz, async);
  id.commit = std::string(build_commit());
  std::vector<methods::RunResult> rows;
  if (!args.get("trace").empty()) {
    trace::start();
    trace::name_thread("main");
  }
  for (const std::string& name : method_names)
    rows.push_back(run_with_progress(name, src, stream, static_cast<uint64_t>(id.seed), run));
  if (trace::on()) {
    trace::stop();
    const int64_t events = trace::recorded(), dropped = trace::write(args.get("trace"));
    std::printf("wrote the trace %s: %lld events%s\n", args.get("trace").c_str(), (long long)events,
                dropped ? str(", ", dropped, " more did not fit (limit) and are not in it").c_str() : "");
  }
  const data::ClassSet& classes = data::class_set(src.preset.classes);
  std::printf("\nxM mIoU %% per sequence (I-Test):\n%s", eval::table_markdown(table_rows(rows, classes)).c_str());
  if (realtime_hz > 0) {
    std::printf("\nsensor-rate protocol, %g Hz (%s clock%s): frames adapted on, and latency from arrival to labels\n",
                realtime_hz, !cost_profile.is_null() ? "profile" : !schedules.is_null() ? "schedule" : "wall",
                async ? ", asynchronous" : "");
    const std::vector<eval::TableRow> table = table_rows(rows, classes);
    std::vector<std::vector<std::string>> cells;
    for (size_t i = 0; i < rows.size(); ++i) {
      const json::Value& rt = rows[i].realtime;
      cells.push_back({rows[i].method, eval::fixed(table[i].avg, 1),
                       eval::fixed(100 * rt.at("adapted_share").as_number(), 0) + "%",
                       eval::fixed(rt.at("latency_p50_ms").as_number(), 1),
                       eval::fixed(rt.at("latency_p99_ms").as_number(), 1)});
    }
    std::printf("%s", eval::markdown_table({"Method", "xM mIoU", "adapted", "p50 ms", "p99 ms"}, cells).c_str());
  }
  const std::string profile = args.get("profile");
  const std::optional<HostPeak> peak = cost_table_peak(!profile.empty());
  for (auto& r : rows) {
    std::printf("\nper-frame cost of %s (%d threads), peak RSS %.0f MB, %lld skipped updates:\n%s", r.method.c_str(),
                num_threads(), r.peak_rss_bytes / 1048576.0, (long long)r.skipped_updates,
                methods::cost_table_markdown(r, peak ? &*peak : nullptr, num_threads()).c_str());
  }
  if (!profile.empty()) write_profiles(profile, rows, *peak, num_threads());
  id.checkpoint_sha256 = sha256_file(args.get("ckpt"), "checkpoint");
  // What comac table --collect matches a result to its planned run by, and checks it against
  // (table_plan.h); the label only for one method's results.
  json::Value meta = json::Value::object();
  meta["command"] = "comac adapt";
  const json::Value identity = id.results_json();
  for (const auto& [key, value] : identity.items())
    if (key != "label" || rows.size() == 1) meta[key] = value;
  meta["threads"] = static_cast<int64_t>(num_threads());
  meta["preset"] = models::preset_to_json(src.preset);
  meta["command_line"] = command_line(argc, argv, "comac adapt");
  write_results(out, stem, rows, classes, meta);
  for (const auto& r : rows)
    if (!r.diagnostics.empty())
      write_diagnostics_plots(out + "/" + stem + "_" + r.method + "_diagnostics.png",
                              out + "/" + stem + "_" + r.method + "_queues.png", r);
  for (const auto& r : rows)  // the drift guard's signals (beyond the paper), when it watched
    if (!r.drift_agreement.empty()) write_drift_plot(out + "/" + stem + "_" + r.method + "_drift.png", r);
  std::printf("\nwrote %s/%s.{json,csv,md}\n", out.c_str(), stem.c_str());
  return 0;
}

}  // namespace comac::cli
