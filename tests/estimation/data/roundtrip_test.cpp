// Round trips between the dataset formats must preserve every value bit for bit.
#include "data_test_util.hpp"
#include "estimation/signal/frf.hpp"

namespace ttfit::data::test {
namespace {

TEST(RoundTrip, Hdf5ToCsvToHdf5IsBitExact) {
  TempDir dir;
  const Dataset original = SampleDataset();
  WriteDataset(original, dir.File("a.h5"));
  const Dataset from_h5 = ReadDataset(dir.File("a.h5"));
  ExpectSameDataset(original, from_h5);

  WriteDataset(from_h5, dir.File("b.csv"));
  const Dataset from_csv = ReadDataset(dir.File("b.csv"));
  ExpectSameDataset(original, from_csv);

  WriteDataset(from_csv, dir.File("c.hdf5"));
  const Dataset again = ReadDataset(dir.File("c.hdf5"));
  ExpectSameDataset(original, again);

  // CSV -> CSV is textually stable too
  WriteDataset(again, dir.File("d.csv"));
  EXPECT_EQ(ReadText(dir.File("b.csv")), ReadText(dir.File("d.csv")));
}

// A tri-tone campaign point: tones played three at a time (record 1..3), each with its
// excitation phase; the per-tone record and tone_phase_deg columns survive HDF5 -> CSV -> HDF5
// bit for bit, and the CSV shows them as whole numbers and shortest round-trip phases.
TEST(RoundTrip, RecordAndTonePhaseOfATriTonePointAreBitExact) {
  TempDir dir;
  Dataset d;
  d.hardware = "one_stage_td";
  MeasuredPoint p;
  p.id = "2000rpm";
  p.output_speed_rpm = 2000;
  p.mean_torque_Nm = 150;
  p.dynamic_torque_Nm = 10;
  p.frequency_Hz = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  p.ttfrf = Awkward(9, 0.5, 5, 11);
  p.phase_deg = Awkward(9, -180, 0, 12);
  p.record = {1, 2, 3, 1, 2, 3, 1, 2, 3};  // "spaced" grouping: 1, 4, 7 Hz in record 1
  p.tone_phase_deg = {0, 90, 359, -0.0, 0.1, 1.0 / 3.0, 2.2250738585072014e-308, -45, 180};
  d.points.push_back(p);
  WriteDataset(d, dir.File("a.h5"));
  const Dataset from_h5 = ReadDataset(dir.File("a.h5"));
  ExpectSameDataset(d, from_h5);
  WriteDataset(from_h5, dir.File("b.csv"));
  const std::string csv = ReadText(dir.File("b.csv"));
  EXPECT_NE(csv.find("point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,"
                     "ttfrf,phase_deg,record,tone_phase_deg\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",3,359\n"), std::string::npos) << csv;       // record 3 of the 3 Hz tone
  EXPECT_NE(csv.find(",1,-0\n"), std::string::npos) << csv;        // -0 stays -0
  const Dataset from_csv = ReadDataset(dir.File("b.csv"));
  ExpectSameDataset(d, from_csv);
  WriteDataset(from_csv, dir.File("c.h5"));
  ExpectSameDataset(d, ReadDataset(dir.File("c.h5")));
  WriteDataset(ReadDataset(dir.File("c.h5")), dir.File("d.csv"));
  EXPECT_EQ(csv, ReadText(dir.File("d.csv")));
}

TEST(RoundTrip, CsvRecordColumnsAreReadAsTheyAreWritten) {
  TempDir dir;
  WriteText(dir.File("x.csv"),
            "# ttfit-dataset 1, hardware=hw\n"
            "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,ttfrf,"
            "tone_phase_deg,record\n"
            "a,750,150,10,locked,1,1.1,30,1\n"
            "a,750,150,10,locked,2,1.2,-60,1.0\n"   // a whole number in any spelling
            "a,750,150,10,locked,3,1.3,0,+2\n"
            "b,1500,150,10,locked,1,1.1,,4e0\n"     // record numbers without phases
            "c,2000,150,10,locked,1,1.1,,\n");      // neither
  const Dataset d = ReadDataset(dir.File("x.csv"));
  ASSERT_EQ(d.points.size(), 3u);
  EXPECT_EQ(d.points[0].record, (std::vector<int>{1, 1, 2}));
  EXPECT_EQ(d.points[0].tone_phase_deg, (std::vector<double>{30, -60, 0}));
  EXPECT_EQ(d.points[1].record, (std::vector<int>{4}));
  EXPECT_TRUE(d.points[1].tone_phase_deg.empty());
  EXPECT_TRUE(d.points[2].record.empty());
  EXPECT_TRUE(d.points[2].tone_phase_deg.empty());
}

// Every shipped campaign goes HDF5 -> CSV -> HDF5 bit for bit (raw records dropped: CSV cannot
// hold them): as shipped, without the per-tone record columns, and with them: from its raw
// records through ProcessRecords when it ships them (dyno_2dof), as shipped when it has them,
// else a hand-made tri-tone grouping.
TEST(RoundTrip, ShippedDatasetsHdf5ToCsvToHdf5WithAndWithoutRecordColumns) {
  TempDir dir;
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(TTFIT_SOURCE_DIR) / "datasets")) {
    if (e.path().extension() != ".h5") continue;
    const std::string name = e.path().stem().string();
    SCOPED_TRACE(name);
    const Dataset shipped = ReadDataset(e.path().string());
    Dataset with = shipped;
    if (Summarize(shipped).n_records > 0) {
      signal::SpectralSettings s;
      s.df_Hz = DefaultProcessResolution(shipped, name);
      for (MeasuredPoint& p : with.points) ProcessRecords(p, s);
    }
    for (MeasuredPoint& p : with.points) {
      if (!p.record.empty()) continue;
      const std::size_t m = p.frequency_Hz.size();
      for (std::size_t i = 0; i < m; ++i) p.record.push_back(static_cast<int>(i % ((m + 2) / 3)) + 1);
      p.tone_phase_deg = Awkward(m, 0, 360, static_cast<unsigned>(m));
    }
    Dataset as_shipped = shipped, without = shipped;
    for (MeasuredPoint& p : without.points) {
      p.record.clear();
      p.tone_phase_deg.clear();
    }
    for (Dataset* d : {&as_shipped, &without, &with}) DropRecords(*d);
    for (const auto& [tag, d] : {std::pair{"as_shipped", &as_shipped}, std::pair{"without_record", &without},
                                 std::pair{"with_record", &with}}) {
      SCOPED_TRACE(tag);
      if (d == &with) {
        for (const MeasuredPoint& p : d->points) {
          EXPECT_EQ(p.record.size(), p.frequency_Hz.size());
          EXPECT_EQ(p.tone_phase_deg.size(), p.frequency_Hz.size());
        }
      }
      const std::string base = dir.File(name + "_" + tag);
      WriteDataset(*d, base + ".h5");
      const Dataset a = ReadDataset(base + ".h5");
      ExpectSameDataset(*d, a);
      WriteDataset(a, base + ".csv");
      const Dataset b = ReadDataset(base + ".csv");
      ExpectSameDataset(*d, b);
      WriteDataset(b, base + "_again.h5");
      ExpectSameDataset(*d, ReadDataset(base + "_again.h5"));
      WriteDataset(ReadDataset(base + "_again.h5"), base + "_again.csv");
      EXPECT_EQ(ReadText(base + ".csv"), ReadText(base + "_again.csv"));
    }
    ++n;
  }
  EXPECT_GE(n, 7);
}

TEST(RoundTrip, PointOrderIsPreservedNotSorted) {
  TempDir dir;
  Dataset d;
  d.hardware = "hw";
  for (const char* id : {"z", "a", "10", "2", "m"}) {
    MeasuredPoint p;
    p.id = id;
    p.frequency_Hz = {1, 2};
    p.ttfrf = {1, 1};
    d.points.push_back(p);
  }
  WriteDataset(d, dir.File("o.h5"));
  const Dataset r = ReadDataset(dir.File("o.h5"));
  ASSERT_EQ(r.points.size(), 5u);
  std::vector<std::string> ids;
  for (const auto& p : r.points) ids.push_back(p.id);
  EXPECT_EQ(ids, (std::vector<std::string>{"z", "a", "10", "2", "m"}));
}

TEST(RoundTrip, CsvLayoutMatchesTheDesignExample) {
  TempDir dir;
  const std::string csv =
      "# ttfit-dataset 1, hardware=one_stage_td\n"
      "point,output_speed_rpm,mean_torque_Nm,dynamic_torque_Nm,clutch,frequency_Hz,ttfrf,"
      "phase_deg,coherence\n"
      "750rpm,750,150,10,locked,0.2,1.003,-0.4,0.99\n"
      "750rpm,750,150,10,locked,0.4,1.012,-0.9,0.98\r\n"
      "1500rpm,1500,150,10,open,0.2,1.1,,\n";
  WriteText(dir.File("x.csv"), csv);
  // optional columns empty for a whole point = absent for that point
  const Dataset d = ReadDataset(dir.File("x.csv"));
  EXPECT_EQ(d.hardware, "one_stage_td");
  ASSERT_EQ(d.points.size(), 2u);
  EXPECT_EQ(d.points[0].id, "750rpm");
  EXPECT_EQ(d.points[0].frequency_Hz, (std::vector<double>{0.2, 0.4}));
  EXPECT_EQ(d.points[0].ttfrf, (std::vector<double>{1.003, 1.012}));
  EXPECT_EQ(d.points[0].phase_deg, (std::vector<double>{-0.4, -0.9}));
  EXPECT_EQ(d.points[0].coherence, (std::vector<double>{0.99, 0.98}));
  EXPECT_EQ(d.points[1].clutch, "open");
  EXPECT_TRUE(d.points[1].phase_deg.empty());
  EXPECT_TRUE(d.points[1].coherence.empty());
  EXPECT_EQ(d.points[0].mean_torque_Nm, 150.0);
  EXPECT_NE(d.FindPoint("1500rpm"), nullptr);
  EXPECT_EQ(d.FindPoint("nope"), nullptr);
}

TEST(RoundTrip, CsvColumnsInAnyOrderAndExtraAttributeColumns) {
  TempDir dir;
  WriteText(dir.File("x.csv"),
            "# ttfit-dataset 1, hardware=tc\n"
            "# a free comment\n"
            "ttfrf,frequency_Hz,point,clutch,dynamic_torque_Nm,mean_torque_Nm,output_speed_rpm,"
            "speed_ratio,input_speed_rpm,excitation,label,speed_frf\n"
            "2.5,3,p1,open,5,100,900,0.5,1800,\"stepped sine, 3 tones\",run 4,12.5\n");
  const Dataset d = ReadDataset(dir.File("x.csv"));
  ASSERT_EQ(d.points.size(), 1u);
  const MeasuredPoint& p = d.points[0];
  EXPECT_EQ(p.ttfrf, std::vector<double>{2.5});
  EXPECT_EQ(p.frequency_Hz, std::vector<double>{3});
  EXPECT_EQ(p.speed_ratio, 0.5);
  EXPECT_EQ(p.input_speed_rpm, 1800.0);
  EXPECT_EQ(p.excitation, "stepped sine, 3 tones");
  EXPECT_EQ(p.label, "run 4");
  EXPECT_EQ(p.speed_frf, std::vector<double>{12.5});
}

TEST(RoundTrip, RecordsRoundTripInHdf5InOrder) {
  TempDir dir;
  Dataset d = SampleDataset();
  d.points[0].records.push_back(SampleRecord("10", 300, true, 10));
  d.points[0].records.push_back(SampleRecord("2", 257, false, 20));
  d.points[0].records.back().phases_deg.clear();  // phases are optional
  d.points[1].records.push_back(SampleRecord("0", 64, true, 30));
  // a point may hold only records (to be processed later)
  MeasuredPoint raw;
  raw.id = "raw_only";
  raw.records.push_back(SampleRecord("0", 128, true, 40));
  d.points.push_back(raw);
  WriteDataset(d, dir.File("r.h5"));
  const Dataset r = ReadDataset(dir.File("r.h5"));
  ExpectSameDataset(d, r);
  EXPECT_EQ(r.points[0].records[0].name, "10");  // creation order, not name order
  EXPECT_EQ(Summarize(r).n_records, 4u);
}

TEST(RoundTrip, RecordsCannotBeWrittenToCsvUnlessDropped) {
  TempDir dir;
  Dataset d = SampleDataset();
  d.points[1].records.push_back(SampleRecord("0", 64, true, 30));
  EXPECT_EQ(DataErrorOf([&] { WriteDataset(d, dir.File("r.csv")); }),
            dir.File("r.csv") +
                ": /points/a 750rpm/records: a CSV file cannot hold raw records; write .h5, or "
                "drop the records first (ttfit data convert --drop-records)");
  EXPECT_FALSE(fs::exists(dir.File("r.csv")));
  EXPECT_FALSE(fs::exists(dir.File("r.csv.tmp")));
  DropRecords(d);
  WriteDataset(d, dir.File("r.csv"));
  ExpectSameDataset(SampleDataset(), ReadDataset(dir.File("r.csv")));
}

TEST(RoundTrip, FilesWithoutCreationOrderAreReadInNaturalNameOrder) {
  // A file made by another tool (no creation-order index): points come in natural name order.
  TempDir dir;
  const std::string path = dir.File("ext.h5");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t g = H5Gcreate2(f, "points", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (const char* id : {"p10", "p2", "p1"}) H5Gclose(H5Gcreate2(g, id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Gclose(g);
  H5Fclose(f);
  SetStringAttr(path, "/", "format", "ttfit-dataset");
  SetDoubleAttr(path, "/", "version", 1);
  SetStringAttr(path, "/", "hardware", "ext");
  for (const char* id : {"p10", "p2", "p1"}) {
    const std::string p = std::string("/points/") + id;
    SetDoubleAttr(path, p, "output_speed_rpm", 1000);
    SetDoubleAttr(path, p, "mean_torque_Nm", 50);
    SetDoubleAttr(path, p, "dynamic_torque_Nm", 5);
    SetStringAttr(path, p, "clutch", "locked");
    ReplaceDataset(path, p + "/frequency_Hz", {1, 2, 3});
    ReplaceDataset(path, p + "/ttfrf", {1, 2, 3});
  }
  const Dataset d = ReadDataset(path);
  ASSERT_EQ(d.points.size(), 3u);
  EXPECT_EQ(d.points[0].id, "p1");
  EXPECT_EQ(d.points[1].id, "p2");
  EXPECT_EQ(d.points[2].id, "p10");
  EXPECT_EQ(d.description, "");  // description is optional on read
}

TEST(Summary, CountsPointsFrequenciesAndOptionalColumns) {
  Dataset d = SampleDataset();
  d.points[1].records.push_back(SampleRecord("0", 64, true, 30));
  const DatasetSummary s = Summarize(d);
  EXPECT_EQ(s.n_points, 3u);
  EXPECT_EQ(s.n_frequencies, LabFrequencies().size() + 7 + 3);
  EXPECT_EQ(s.n_records, 1u);
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_EQ(s.points[0].f_min_Hz, 0.2);
  EXPECT_EQ(s.points[0].f_max_Hz, 100.0);
  EXPECT_EQ(s.points[0].n_frequencies, 88u);  // the lab grid has 88 tones
  EXPECT_TRUE(s.points[0].has_phase);
  EXPECT_TRUE(s.points[0].has_coherence);
  EXPECT_FALSE(s.points[0].has_speed_frf);
  EXPECT_TRUE(s.points[1].has_speed_frf);
  EXPECT_EQ(s.points[1].n_records, 1u);
  EXPECT_TRUE(s.points[0].has_record);
  EXPECT_TRUE(s.points[0].has_tone_phase);
  EXPECT_TRUE(s.points[1].has_record);
  EXPECT_FALSE(s.points[1].has_tone_phase);
  EXPECT_FALSE(s.points[2].has_record);
  const std::string text = FormatSummary(s);
  EXPECT_NE(text.find("points:      3 (98 frequencies, 1 raw records)"), std::string::npos) << text;
  EXPECT_NE(text.find("phase,coherence,record,tone_phase"), std::string::npos) << text;
  EXPECT_NE(text.find("speed_frf,record "), std::string::npos) << text;
}

}  // namespace
}  // namespace ttfit::data::test
