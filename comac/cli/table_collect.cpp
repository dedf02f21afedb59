#include "comac/cli/table_collect.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include "tensor/error.h"

namespace comac::cli {

namespace {
namespace fs = std::filesystem;

struct Candidate {
  std::string file;
  json::Value doc;
  std::vector<std::string> differences;  // "<field> is X, the plan's Y"
};

std::vector<std::string> differences(const json::Value& result, const json::Value& planned) {
  std::vector<std::string> out;
  const auto& want = planned.items();
  for (size_t i = kKeyFields; i < want.size(); ++i) {
    const std::string got = result.at(want[i].first).dump(-1), exp = want[i].second.dump(-1);
    if (got != exp) out.push_back(want[i].first + " is " + (result.at(want[i].first).is_null() ? "absent" : got) +
                                  ", the plan's " + exp);
  }
  return out;
}

// Same scores: the per-sequence results and the per-frame curve.
bool same_scores(const json::Value& a, const json::Value& b) {
  const json::Value &ra = a.at("results")[0], &rb = b.at("results")[0];
  for (const char* k : {"sequences", "frame_miou"})
    if (ra.has(k) != rb.has(k) || (ra.has(k) && ra.at(k).dump(-1) != rb.at(k).dump(-1))) return false;
  return true;
}
}  // namespace

Collection collect_results(const Plan& plan, const std::vector<std::string>& dirs, bool allow_mixed) {
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    const bool fresh = index.emplace(plan.runs[i].key(), i).second;
    COMAC_CHECK(fresh, "comac table: the plan holds run ", plan.runs[i].key(), " twice");
  }
  std::vector<std::vector<Candidate>> found(plan.runs.size());
  Collection c;
  for (const std::string& dir : dirs) {
    COMAC_CHECK(fs::is_directory(dir), "comac table --collect ", dir, ": not a folder");
    std::vector<std::string> files;
    for (const fs::directory_entry& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) {
      json::Value doc = json::parse_file(f);
      const json::Value id = result_identity(doc);
      const std::string key = id.is_null() ? "" : identity_key(id);
      if (key.empty()) {
        c.others.push_back(f);
        continue;
      }
      auto it = index.find(key);
      if (it == index.end()) {
        c.unplanned.push_back(f);
        continue;
      }
      found[it->second].push_back({f, std::move(doc), differences(id, plan.runs[it->second].identity())});
    }
  }
  std::vector<std::string> refused;
  c.files.assign(plan.runs.size(), "");
  c.docs.assign(plan.runs.size(), json::Value());
  for (size_t i = 0; i < plan.runs.size(); ++i) {
    std::vector<Candidate>& cands = found[i];
    if (cands.empty()) {
      c.missing.push_back(i);
      continue;
    }
    size_t pick = 0;
    while (pick < cands.size() && !cands[pick].differences.empty()) ++pick;
    if (pick == cands.size()) {  // no result matches the plan in full
      for (const std::string& d : cands[0].differences) (allow_mixed ? c.mixed : refused).push_back(cands[0].file + ": " + d);
      if (!allow_mixed) continue;
      pick = 0;
    }
    for (size_t k = 0; k < cands.size(); ++k)
      if (k != pick)
        c.duplicates.push_back(cands[k].file + ": the same run as " + cands[pick].file + ", counted once" +
                               (same_scores(cands[k].doc, cands[pick].doc) ? "" : " (its scores differ)"));
    c.files[i] = cands[pick].file;
    c.docs[i] = std::move(cands[pick].doc);
  }
  if (!refused.empty()) {
    std::string msg = "comac table --collect: results differ from the plan (rerun them at the plan's commit, "
                      "checkpoint, settings and build, or pass --allow-mixed to count them anyway):";
    for (const std::string& r : refused) msg += "\n  " + r;
    throw Error(msg);
  }
  return c;
}

}  // namespace comac::cli
