// Smoke test of `ttfit data info/convert` through the executable (skipped when the ttfit binary
// has not been built: this test target links only ttfit_data).
#include "data_test_util.hpp"

#include <cstdio>
#include <cstdlib>
#include <sys/wait.h>

namespace ttfit::data::test {
namespace {

struct CliRun {
  int code = -1;
  std::string out;
};

CliRun RunTtfit(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(TTFIT_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(DataCli, InfoConvertAndExitCodes) {
  ASSERT_TRUE(fs::exists(TTFIT_BINARY)) << "ttfit binary not built: " << TTFIT_BINARY;
  TempDir dir;
  Dataset d = SampleDataset();
  d.points[1].records.push_back(SampleRecord("0", 2560, true, 3));
  WriteDataset(d, dir.File("a.h5"));

  CliRun info = RunTtfit("data info '" + dir.File("a.h5") + "'");
  ASSERT_EQ(info.code, 0) << info.out;
  EXPECT_NE(info.out.find("points:      3 (98 frequencies, 1 raw records)"), std::string::npos)
      << info.out;
  CliRun json = RunTtfit("data info --json '" + dir.File("a.h5") + "'");
  ASSERT_EQ(json.code, 0) << json.out;
  EXPECT_NE(json.out.find("\"n_records\": 1"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"has_record\": true"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"has_tone_phase\": false"), std::string::npos) << json.out;
  EXPECT_NE(info.out.find("record,tone_phase"), std::string::npos) << info.out;

  // records cannot go to CSV: bad input, exit 2, nothing written
  CliRun bad = RunTtfit("data convert '" + dir.File("a.h5") + "' '" + dir.File("b.csv") + "'");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_FALSE(fs::exists(dir.File("b.csv")));
  CliRun ok = RunTtfit("data convert --drop-records '" + dir.File("a.h5") + "' '" + dir.File("b.csv") + "'");
  ASSERT_EQ(ok.code, 0) << ok.out;
  DropRecords(d);
  ExpectSameDataset(d, ReadDataset(dir.File("b.csv")));

  // --process rebuilds the FRF from the raw records (here random noise records: any valid
  // result will do, the chain itself is tested in process_test.cpp)
  CliRun proc = RunTtfit("data convert --process --df 0.2 --window uniform '" + dir.File("a.h5") +
                      "' '" + dir.File("p.h5") + "'");
  ASSERT_EQ(proc.code, 0) << proc.out;
  const Dataset p = ReadDataset(dir.File("p.h5"));
  EXPECT_EQ(p.points[1].frequency_Hz, (std::vector<double>{1.2, 7.0, 33.4}));
  EXPECT_EQ(p.points[1].speed_frf.size(), 3u);
  // the one record played all three tones, with the record's phases
  EXPECT_EQ(p.points[1].record, (std::vector<int>{1, 1, 1}));
  EXPECT_TRUE(SameVector(p.points[1].tone_phase_deg, SampleRecord("0", 2560, true, 3).phases_deg));

  CliRun missing = RunTtfit("data info '" + dir.File("none.h5") + "'");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find(dir.File("none.h5") + ": file does not exist"), std::string::npos)
      << missing.out;
}

}  // namespace
}  // namespace ttfit::data::test
