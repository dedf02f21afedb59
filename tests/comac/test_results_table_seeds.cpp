// Rows over several seeds: the mean and sample standard deviation of hand-made runs, and the
// bold rule (one run a row: every cell equal to the best; means: the best only where it beats
// every other row by more than the two standard deviations added).
#include <gtest/gtest.h>

#include <cmath>

#include "comac/eval/results_table.h"
#include "tests/support/error_text.h"

namespace comac::eval {
namespace {

TableRow run(const std::string& label, std::vector<double> miou, double avg, std::vector<double> curve = {1, NAN}) {
  TableRow r;
  r.label = label;
  r.sequences = {"A", "B"};
  r.miou = std::move(miou);
  r.avg = avg;
  r.curve = std::move(curve);
  return r;
}

TEST(ResultsTableSeeds, MeanAndSampleStandardDeviation) {
  const TableRow m = mean_row({run("x", {1, 10}, 4, {1, NAN}), run("x", {2, 10}, 5, {2, NAN}),
                               run("x", {3, 10}, 6, {6, 3})});
  EXPECT_EQ(m.n, 3);
  EXPECT_DOUBLE_EQ(m.miou[0], 2.0);
  EXPECT_DOUBLE_EQ(m.miou_std[0], 1.0);  // sqrt(((1-2)^2 + 0 + (3-2)^2) / (3 - 1))
  EXPECT_DOUBLE_EQ(m.miou[1], 10.0);
  EXPECT_DOUBLE_EQ(m.miou_std[1], 0.0);
  EXPECT_DOUBLE_EQ(m.avg, 5.0);
  EXPECT_DOUBLE_EQ(m.avg_std, 1.0);
  EXPECT_DOUBLE_EQ(m.curve[0], 3.0);
  EXPECT_DOUBLE_EQ(m.curve[1], 3.0);  // frames without a score in some runs: the mean of the others
  const TableRow one = run("y", {1, 2}, 3);
  EXPECT_EQ(mean_row({one}).miou, one.miou);
  EXPECT_EQ(mean_row({one}).n, 1);
  TableRow odd = run("x", {1, 2}, 3);
  odd.sequences = {"A", "C"};
  EXPECT_NE(test::error_text([&] { mean_row({one, odd}); }).find("'y'"), std::string::npos);
}

TEST(ResultsTableSeeds, BoldOnlyBeyondTheSpread) {
  auto seeds = [](const std::string& label, double a, double b) {
    return mean_row({run(label, {a - 1, b - 1}, a - 1), run(label, {a + 1, b + 1}, a + 1)});  // std sqrt(2)
  };
  // Column A: 10 against 5 (5 > 2 sqrt 2): bold. Column B: 10 against 8 (2 < 2 sqrt 2): none.
  const std::string md = table_markdown({seeds("top", 10, 10), seeds("low", 5, 8)});
  EXPECT_NE(md.find("| top |  | **10.0 ± 1.4** | 10.0 ± 1.4 | **10.0 ± 1.4** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| low |  | 5.0 ± 1.4 | 8.0 ± 1.4 | 5.0 ± 1.4 |"), std::string::npos) << md;
  // One run a row: ties are all bold, as the tables have always been.
  const std::string single = table_markdown({run("p", {3, 1}, 2), run("q", {3, 2}, 2.5)});
  EXPECT_NE(single.find("| p |  | **3.0** | 1.0 | 2.0 |"), std::string::npos) << single;
  EXPECT_NE(single.find("| q |  | **3.0** | **2.0** | **2.5** |"), std::string::npos) << single;
  const std::string csv = table_csv({seeds("top", 10, 10), seeds("low", 5, 8)});
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "method,type,A,A_std,B,B_std,avg,avg_std,n,ms_per_frame,peak_mb");
}

}  // namespace
}  // namespace comac::eval
