// comac::build_commit() (recorded in every results file as "commit") names the commit of the
// source tree the binary was built from, checked against git itself: a 40-digit commit of this
// repository that is HEAD or an ancestor of it (commits made after the build are fine). It
// used to be the HEAD of the directory a run started in: "unknown" from outside the tree, or
// another repository's commit. Sources inside another repository name nothing ("unknown").
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "comac/version.h"

namespace {

// stdout of a shell command and its exit status.
std::pair<std::string, int> run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>/dev/null").c_str(), "r");
  if (!p) return {"", -1};
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return {out, rc};
}

}  // namespace

TEST(BuildCommit, IsACommitOfTheSourceTreeTheBinaryWasBuiltFrom) {
  const std::string src = COMAC_TEST_SOURCE_DIR;
  const std::string git = "git -C '" + src + "' ";
  const auto [head, rc] = run(git + "rev-parse HEAD");
  const auto [top, rc_top] = run(git + "rev-parse --show-toplevel");
  const std::string c = comac::build_commit();
  // No git here, a tree without its history, or sources inside another repository (whose HEAD
  // is not theirs): nothing to name.
  if (rc != 0 || rc_top != 0 || std::filesystem::weakly_canonical(top) != std::filesystem::weakly_canonical(src)) {
    EXPECT_EQ(c, "unknown");
    GTEST_SKIP() << "the source tree is not the top of a git repository here";
  }
  ASSERT_EQ(c.size(), 40u) << c;
  EXPECT_EQ(c.find_first_not_of("0123456789abcdef"), std::string::npos) << c;
  EXPECT_EQ(run(git + "cat-file -e " + c + "^{commit}").second, 0) << c << " is not a commit of " << src;
  EXPECT_EQ(run(git + "merge-base --is-ancestor " + c + " HEAD").second, 0)
      << c << " is neither HEAD (" << head << ") nor an ancestor of it";
}
