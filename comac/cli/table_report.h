// Writes a table from collected runs: README.md (Table 1 per benchmark, the ablation table),
// results.json, a CSV per table, an mIoU-over-time plot and a cost-gain picture (with its CSV)
// per benchmark. Every table comac table writes goes through here, whichever engine ran the runs.
#pragma once
#include <string>
#include <vector>

#include "comac/cli/cost_bench.h"
#include "comac/cli/table_collect.h"
#include "comac/cli/table_plan.h"

namespace comac::cli {

struct ReportContext {
  std::string out;           // folder of the table
  std::string preset_name;
  json::Value preset;        // models::preset_to_json of the table's preset
  std::string command_line;  // as typed
  std::vector<std::string> folders;  // where the results were collected from
  bool allow_mixed = false;
  const CostBench* cost = nullptr;  // --cost-bench: the cost-gain picture's ms/frame, else the runs'
};

void write_table_report(const Plan& plan, const Collection& collection, const ReportContext& ctx);

}  // namespace comac::cli
