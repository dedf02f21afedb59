// Rows that are not the paper's Table 1 carry a marker and a legend line in the Markdown, a
// column in the CSV and a field in the JSON; tables of the paper's rows only stay as they were.
#include <gtest/gtest.h>

#include "comac/eval/results_table.h"

namespace comac::eval {
namespace {

TableRow row(const std::string& label, bool beyond) {
  TableRow r;
  r.label = label;
  r.sequences = {"A"};
  r.miou = {10};
  r.avg = 10;
  r.beyond_paper = beyond;
  return r;
}

TEST(BeyondPaper, ThePapersTable1Methods) {
  for (const char* m : {"source", "pslabel", "tent", "lame", "xmuda_pl", "mmtta", "mmtta_rs", "cotta", "eata", "comac"})
    EXPECT_TRUE(paper_method(m)) << m;
  for (const char* m : {"eta", "bn", "comac-static", "latte", "", "CoMAC"}) EXPECT_FALSE(paper_method(m)) << m;
}

TEST(BeyondPaper, MarkedInEveryFormat) {
  const std::string md = table_markdown({row("CoMAC", false), row("ETA", true)});
  EXPECT_NE(md.find("| ETA \u2020 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| CoMAC |"), std::string::npos) << md;
  EXPECT_NE(md.find("\u2020 beyond the paper"), std::string::npos) << md;
  const std::string csv = table_csv({row("CoMAC", false), row("ETA", true)});
  EXPECT_EQ(csv, "method,type,A,avg,ms_per_frame,peak_mb,beyond_paper\nCoMAC,,10.0,10.0,0.0,0.0,0\n"
                 "ETA,,10.0,10.0,0.0,0.0,1\n");
  const json::Value j = table_json({row("CoMAC", false), row("ETA", true)});
  EXPECT_FALSE(j[0].has("beyond_paper"));
  EXPECT_TRUE(j[1].at("beyond_paper").as_bool("beyond_paper"));
}

TEST(BeyondPaper, PaperOnlyTablesUnchanged) {
  const std::string md = table_markdown({row("CoMAC", false)});
  EXPECT_EQ(md.find("beyond"), std::string::npos);
  EXPECT_EQ(md.find("\u2020"), std::string::npos);
  EXPECT_EQ(table_csv({row("CoMAC", false)}), "method,type,A,avg,ms_per_frame,peak_mb\nCoMAC,,10.0,10.0,0.0,0.0\n");
}

}  // namespace
}  // namespace comac::eval
