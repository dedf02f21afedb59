// Gathers the results of a table plan from any number of folders (the runs of one machine, of
// several, of a rerun), matching each result file to its planned run by what it is (bench,
// order, row, seeds) and checking the rest of what it depends on (method, settings, frames,
// checkpoint hash, commit, instruction set) against the plan.
#pragma once
#include <string>
#include <vector>

#include "comac/cli/table_plan.h"
#include "comac/util/json.h"

namespace comac::cli {

struct Collection {
  std::vector<std::string> files;  // per planned run: the result file counted ("" = missing)
  std::vector<json::Value> docs;   // per planned run: its contents
  std::vector<size_t> missing;     // planned runs without a result
  // Results counted although they differ from the plan (--allow-mixed): "<file>: <field> ...".
  std::vector<std::string> mixed;
  // Further files of a run already counted (a rerun, a copy in another folder): counted once.
  std::vector<std::string> duplicates;
  std::vector<std::string> unplanned;  // result files of runs the plan does not hold
  std::vector<std::string> others;     // JSON files that are not one labelled comac adapt run
};

// Reads every *.json directly inside each folder, in the order given (files by name). A run
// found more than once counts once: the first that matches the plan in full, else (with
// allow_mixed) the first. Without allow_mixed a run whose only results differ from the plan is
// a comac::Error naming each such file and field.
Collection collect_results(const Plan& plan, const std::vector<std::string>& dirs, bool allow_mixed);

}  // namespace comac::cli
