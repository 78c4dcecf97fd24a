// UFF dataset 58 (docs/dataset_format.md "UFF58"): every shipped dataset round-trips through
// ASCII and binary UFF58, its raw time records included; the reader reads files written here
// from the published field layout (an independent writer: FORTRAN formats through printf, not
// the library's writer), a multi-dataset file with FRFs at several speeds given on the z axis,
// single-precision and binary data, other dataset types skipped, and another writer's tri-tone
// time records (grouped into records, tones found, processed to the FRF the signals hold); bad
// files are refused naming the dataset and line.
#include "estimation/data/dataset.hpp"
#include "estimation/signal/frf.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace ttfit::data {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_uff_" + std::to_string(::getpid()) + "_" + name);
}

void ExpectNear(const std::vector<double>& a, const std::vector<double>& b, double rel, double abs, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], rel * std::abs(b[i]) + abs) << what << "[" << i << "]";
}

void ExpectSameDataset(const Dataset& got, const Dataset& want, bool binary) {
  const double rel = binary ? 1e-14 : 1e-11;  // ASCII: E20.12, 13 digits
  EXPECT_EQ(got.hardware, want.hardware);
  EXPECT_EQ(got.description, want.description);
  ASSERT_EQ(got.points.size(), want.points.size());
  for (size_t k = 0; k < want.points.size(); ++k) {
    const auto& g = got.points[k];
    const auto& w = want.points[k];
    EXPECT_EQ(g.id, w.id);
    EXPECT_EQ(g.output_speed_rpm, w.output_speed_rpm);
    EXPECT_EQ(g.mean_torque_Nm, w.mean_torque_Nm);
    EXPECT_EQ(g.dynamic_torque_Nm, w.dynamic_torque_Nm);
    EXPECT_EQ(g.clutch, w.clutch);
    EXPECT_EQ(g.input_speed_rpm, w.input_speed_rpm);
    EXPECT_EQ(g.speed_ratio, w.speed_ratio);
    EXPECT_EQ(g.excitation, w.excitation);
    EXPECT_EQ(g.label, w.label);
    EXPECT_EQ(g.processing, w.processing);
    ExpectNear(g.frequency_Hz, w.frequency_Hz, binary ? 0 : 1e-12, 0, w.id + " frequency");
    ExpectNear(g.ttfrf, w.ttfrf, rel, 0, w.id + " ttfrf");
    // a complex FRF holds the phase modulo 360 degrees (the reader gives (-180, 180])
    ASSERT_EQ(g.phase_deg.size(), w.phase_deg.size()) << w.id;
    for (size_t i = 0; i < w.phase_deg.size(); ++i) {
      EXPECT_NEAR(std::remainder(g.phase_deg[i] - w.phase_deg[i], 360.0), 0, binary ? 1e-12 : 1e-9) << w.id << " phase[" << i << "]";
    }
    ExpectNear(g.coherence, w.coherence, binary ? 0 : 1e-12, 0, w.id + " coherence");
    ExpectNear(g.speed_frf, w.speed_frf, binary ? 0 : 1e-12, 0, w.id + " speed_frf");
    EXPECT_EQ(g.record, w.record) << w.id;
    ExpectNear(g.tone_phase_deg, w.tone_phase_deg, 0, binary ? 0 : 1e-9, w.id + " tone_phase");
    ASSERT_EQ(g.records.size(), w.records.size()) << w.id;
    for (size_t r = 0; r < w.records.size(); ++r) {
      const RawRecord& gr = g.records[r];
      const RawRecord& wr = w.records[r];
      const std::string what = w.id + " record " + wr.name;
      EXPECT_EQ(gr.name, wr.name) << what;
      EXPECT_EQ(gr.fs_Hz, wr.fs_Hz) << what;
      ExpectNear(gr.tones_Hz, wr.tones_Hz, binary ? 0 : 1e-12, 0, what + " tones");
      ExpectNear(gr.phases_deg, wr.phases_deg, binary ? 0 : 1e-12, 1e-300, what + " phases");
      // each value to E20.12's 13 significant digits (ASCII), exactly (binary)
      const auto channel = [&](const std::vector<double>& a, const std::vector<double>& b, const char* name) {
        ExpectNear(a, b, binary ? 0 : 1e-12, 0, what + " " + name);
      };
      channel(gr.t_in_Nm, wr.t_in_Nm, "t_in");
      channel(gr.t_out_Nm, wr.t_out_Nm, "t_out");
      channel(gr.s_in_rpm, wr.s_in_rpm, "s_in");
      channel(gr.s_out_rpm, wr.s_out_rpm, "s_out");
    }
  }
}

class ShippedUff : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedUff, RoundTripsThroughAsciiAndBinary) {
  const Dataset ds = ReadDataset(std::string(TTFIT_SOURCE_DIR) + "/datasets/" + GetParam() + ".h5");
  for (bool binary : {false, true}) {
    const fs::path f = Temp(GetParam() + (binary ? "_b.uff" : ".unv"));
    if (binary) {
      WriteDatasetUffBinary(ds, f.string());
    } else {
      WriteDataset(ds, f.string());
    }
    ExpectSameDataset(ReadDataset(f.string()), ds, binary);
    fs::remove(f);
  }
}

std::vector<std::string> ShippedDatasets() {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(std::string(TTFIT_SOURCE_DIR) + "/datasets")) {
    if (e.path().extension() == ".h5") v.push_back(e.path().stem().string());
  }
  std::sort(v.begin(), v.end());
  return v;
}

INSTANTIATE_TEST_SUITE_P(Datasets, ShippedUff, ::testing::ValuesIn(ShippedDatasets()),
                         [](const auto& info) { return info.param; });

// ---- an independent writer: the published layout of dataset 58, field by field ------------

std::string Line80(const std::string& s) {
  char b[96];
  std::snprintf(b, sizeof b, "%-80s\n", s.c_str());
  return b;
}

// Records 1-11 of a 58 record: ID lines, DOF (2(I5,I10),2(1X,10A1,I10,I4)), data form
// (3I10,3E13.5), four axis records (I10,3I5,2(1X,20A1)).
std::string Header58(const char* id1, int fn_type, int fn_id, const char* resp, const char* ref, int ord, int n, int even,
                     double x0, double dx, double z, int z_type, int x_type = 18) {
  std::string s = Line80(id1) + Line80("NONE") + Line80("24-Dec-26 10:00:00") + Line80("NONE") + Line80("NONE");
  char b[256];
  std::snprintf(b, sizeof b, "%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d\n", fn_type, fn_id, 1, 0, resp, 101, 3, ref, 1, 3);
  s += b;
  std::snprintf(b, sizeof b, "%10d%10d%10d%13.5E%13.5E%13.5E\n", ord, n, even, x0, dx, z);
  s += b;
  std::snprintf(b, sizeof b, "%10d%5d%5d%5d %-20s %-20s\n", x_type, 0, 0, 0, x_type == 17 ? "Time" : "Frequency", x_type == 17 ? "s" : "Hz");
  s += b;
  std::snprintf(b, sizeof b, "%10d%5d%5d%5d %-20s %-20s\n", 13, 1, 1, 0, "Torque", "Nm");
  s += b;
  std::snprintf(b, sizeof b, "%10d%5d%5d%5d %-20s %-20s\n", 13, 1, 1, 0, "Torque", "Nm");
  s += b;
  std::snprintf(b, sizeof b, "%10d%5d%5d%5d %-20s %-20s\n", z_type, 0, 0, 0, "Speed", "rpm");
  s += b;
  return s;
}

std::complex<double> H(double f, double rpm) { return {1.0 / (1.0 + f / 10.0), -f / (30.0 + rpm / 100.0)}; }

TEST(UffReader, ReadsAMultiDatasetFileWrittenFromThePublishedLayout) {
  std::string text;
  // a header dataset (151) of another kind first: skipped
  text += "    -1\n   151\n" + Line80("model") + Line80("desc") + Line80("app") + "    -1\n";
  const double rpms[] = {1000, 1500, 2000};
  for (int k = 0; k < 3; ++k) {
    // complex single precision, even spacing 2 Hz from 2 Hz: 6E13.5, three complex values a line
    text += "    -1\n    58\n" + Header58("rig 7 damper", 4, k + 1, "TORQUE_OUT", "TORQUE_IN", 5, 10, 1, 2.0, 2.0, rpms[k], 19);
    for (int i = 0; i < 10; ++i) {
      const auto h = H(2.0 + 2.0 * i, rpms[k]);
      char b[40];
      std::snprintf(b, sizeof b, "%13.5E%13.5E", h.real(), h.imag());
      text += b;
      if (i % 3 == 2 || i == 9) text += "\n";
    }
    text += "    -1\n";
    // its coherence: real single, uneven (x, y pairs), 6E13.5
    text += "    -1\n    58\n" + Header58("rig 7 damper", 6, 10 + k, "TORQUE_OUT", "TORQUE_IN", 2, 10, 0, 0, 0, rpms[k], 19);
    for (int i = 0; i < 10; ++i) {
      char b[40];
      std::snprintf(b, sizeof b, "%13.5E%13.5E", 2.0 + 2.0 * i, 0.9 + 0.01 * i);
      text += b;
      if (i % 3 == 2 || i == 9) text += "\n";
    }
    text += "    -1\n";
  }
  const fs::path f = Temp("published.uff");
  std::ofstream(f, std::ios::binary) << text;
  const Dataset ds = ReadDataset(f.string());
  EXPECT_EQ(ds.hardware, "rig 7 damper");
  ASSERT_EQ(ds.points.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const auto& p = ds.points[static_cast<size_t>(k)];
    EXPECT_EQ(p.id, fmt::format("{}rpm", rpms[k]));
    EXPECT_EQ(p.output_speed_rpm, rpms[k]);
    ASSERT_EQ(p.frequency_Hz.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      const double fr = 2.0 + 2.0 * i;
      EXPECT_NEAR(p.frequency_Hz[static_cast<size_t>(i)], fr, 1e-12);
      const auto h = H(fr, rpms[k]);
      EXPECT_NEAR(p.ttfrf[static_cast<size_t>(i)], std::abs(h), 1e-5 * std::abs(h));  // single precision, 6 digits
      EXPECT_NEAR(p.phase_deg[static_cast<size_t>(i)], std::arg(h) * 180 / kPi, 1e-3);
      EXPECT_NEAR(p.coherence[static_cast<size_t>(i)], 0.9 + 0.01 * i, 1e-6);
    }
  }
  fs::remove(f);
}

TEST(UffReader, ReadsBinary58bWithDoubleComplexUnevenData) {
  const std::vector<double> freqs = {1.0, 1.25, 3.3333333333333335, 7.1, 12.123456789};
  std::string data;
  for (double fr : freqs) {
    const auto h = H(fr, 1200);
    for (double v : {fr, h.real(), h.imag()}) {
      char b[8];
      std::memcpy(b, &v, 8);
      data.append(b, 8);
    }
  }
  char head[128];
  // Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12): 58b, little-endian (1), IEEE 754 (2), 11 lines, bytes
  std::snprintf(head, sizeof head, "%6d%1s%6d%6d%12d%12zu%6d%6d%12d%12d\n", 58, "b", 1, 2, 11, data.size(), 0, 0, 0, 0);
  const std::string text = "    -1\n" + std::string(head) +
                           Header58("binary rig", 4, 1, "T_out", "T_in", 6, static_cast<int>(freqs.size()), 0, 0, 0, 1200, 19) +
                           data + "\n    -1\n";
  const fs::path f = Temp("binary.uff");
  std::ofstream(f, std::ios::binary) << text;
  const Dataset ds = ReadDataset(f.string());
  ASSERT_EQ(ds.points.size(), 1u);
  const auto& p = ds.points[0];
  EXPECT_EQ(p.frequency_Hz, freqs);  // doubles, exactly
  for (size_t i = 0; i < freqs.size(); ++i) {
    EXPECT_NEAR(p.ttfrf[i], std::abs(H(freqs[i], 1200)), 1e-15);
    EXPECT_NEAR(p.phase_deg[i], std::arg(H(freqs[i], 1200)) * 180 / kPi, 1e-12);
  }
  fs::remove(f);
}

// Another writer's time records: two tri-tone records at 1500 rpm, sampled at 3000 Hz (record 7's
// increment 3.33333E-04 gives 1/dx = 3000.003, taken as 3000), channels T_IN and T_OUT in
// double precision (4E20.12), no ttfit keys and no tone lists. Read: two records in file order,
// the tones found from T_in exactly, the samples to E20.12; processed as the lab does, the FRF
// equals that of the same signals processed from memory (1e-9: the samples' 13 digits), and
// the transmissibility the signals were made with to 1e-4 (1.4e-5 measured: the symmetric Hann window's leakage
// of the 100 Nm mean and of the other tones, O(1/(N d)) with N = 3000, d >= 5 bins).
TEST(UffReader, ReadsAnotherWritersTimeRecordsAndProcessesThem) {
  const double fs = 3000, rpm = 1500;
  const size_t n = 6000;  // 2 s: df 1 Hz, the tones on its grid
  const std::vector<std::vector<double>> tones = {{10, 20, 30}, {15, 25, 35}};
  const std::vector<double> phases = {0.3, 2.1, 4.0};
  const auto gain = [](double f) { return std::polar(1.0 / (1.0 + f / 20.0), -f / 50.0); };
  Dataset want;
  want.hardware = "other rig";
  want.description = "NONE";  // ID line 2 as that writer fills it
  MeasuredPoint wp;
  wp.id = "1500rpm";
  wp.output_speed_rpm = rpm;
  std::string text;
  for (size_t r = 0; r < tones.size(); ++r) {
    RawRecord rec;
    rec.name = std::to_string(r + 1);
    rec.fs_Hz = fs;
    rec.tones_Hz = tones[r];
    for (size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) / fs;
      double a = 100, b = 50;
      for (size_t i = 0; i < 3; ++i) {
        const double w = 2 * kPi * tones[r][i] * t + phases[i];
        a += 10 * std::sin(w);
        b += 10 * std::abs(gain(tones[r][i])) * std::sin(w + std::arg(gain(tones[r][i])));
      }
      rec.t_in_Nm.push_back(a);
      rec.t_out_Nm.push_back(b);
    }
    for (const auto& [resp, v] : {std::pair{"T_IN", &rec.t_in_Nm}, std::pair{"T_OUT", &rec.t_out_Nm}}) {
      text += "    -1\n    58\n" + Header58("other rig", 1, static_cast<int>(r + 1), resp, "NONE", 4, static_cast<int>(n), 1, 0.0, 1.0 / fs, rpm, 19, 17);
      for (size_t k = 0; k < n; ++k) {
        char b[32];
        std::snprintf(b, sizeof b, "%20.12E", (*v)[k]);
        text += b;
        if (k % 4 == 3 || k + 1 == n) text += "\n";
      }
      text += "    -1\n";
    }
    wp.records.push_back(rec);
  }
  want.points.push_back(wp);
  const fs::path f = Temp("time.uff");
  std::ofstream(f, std::ios::binary) << text;
  Dataset got = ReadDataset(f.string());
  fs::remove(f);
  ASSERT_EQ(got.points.size(), 1u);
  ExpectSameDataset(got, want, false);  // tones exact (to 1e-12), fs exactly 3000, samples to E20.12
  // ttfit's own writer: a point of raw records only (no FRF yet), tri-tone records with phases
  for (auto& rec : got.points[0].records) rec.phases_deg = {17.188733853924695, 120.32113697747287, 229.18311805232929};
  for (bool binary : {false, true}) {
    const fs::path own = Temp(binary ? "time_b.uff" : "time.unv");
    if (binary) {
      WriteDatasetUffBinary(got, own.string());
    } else {
      WriteDataset(got, own.string());
    }
    ExpectSameDataset(ReadDataset(own.string()), got, binary);
    fs::remove(own);
  }

  signal::SpectralSettings settings;
  settings.df_Hz = DefaultProcessResolution(got, f.string());
  EXPECT_EQ(settings.df_Hz, 1.0);
  ProcessRecords(got.points[0], settings);
  ProcessRecords(want.points[0], settings);
  const auto& g = got.points[0];
  ASSERT_EQ(g.frequency_Hz, (std::vector<double>{10, 15, 20, 25, 30, 35}));
  EXPECT_EQ(g.record, (std::vector<int>{1, 2, 1, 2, 1, 2}));
  ExpectNear(g.ttfrf, want.points[0].ttfrf, 1e-9, 0, "ttfrf against the signals processed from memory");
  ExpectNear(g.phase_deg, want.points[0].phase_deg, 0, 1e-7, "phase against the signals processed from memory");
  for (size_t i = 0; i < g.frequency_Hz.size(); ++i) {
    EXPECT_NEAR(g.ttfrf[i], std::abs(gain(g.frequency_Hz[i])), 1e-4 * std::abs(gain(g.frequency_Hz[i]))) << g.frequency_Hz[i] << " Hz";
  }
}

// Tones on adjacent bins of the record's grid and tones two bins apart with equal phases (where a
// window's main lobes would merge them) are found exactly.
TEST(UffReader, FindsTonesOnAdjacentBinsOfTheRecordsGrid) {
  const double fs = 1000;
  const size_t n = 1000;  // 1 s: the grid is 1 Hz
  for (const std::vector<double>& tones : {std::vector<double>{10, 11, 12}, std::vector<double>{10, 12, 14}}) {
    std::string text;
    for (const char* resp : {"T_in", "T_out"}) {
      text += "    -1\n    58\n" + Header58("rig", 1, 1, resp, "NONE", 4, static_cast<int>(n), 1, 0.0, 1.0 / fs, 1500, 19, 17);
      for (size_t k = 0; k < n; ++k) {
        double v = 100;
        for (double f : tones) v += 10 * std::sin(2 * kPi * f * static_cast<double>(k) / fs + 0.5);
        char b[32];
        std::snprintf(b, sizeof b, "%20.12E", v);
        text += b;
        if (k % 4 == 3 || k + 1 == n) text += "\n";
      }
      text += "    -1\n";
    }
    const fs::path f = Temp("adjacent.uff");
    std::ofstream(f, std::ios::binary) << text;
    const Dataset ds = ReadDataset(f.string());
    fs::remove(f);
    ASSERT_EQ(ds.points.size(), 1u);
    ASSERT_EQ(ds.points[0].records.size(), 1u);
    EXPECT_EQ(ds.points[0].records[0].tones_Hz, tones);
    EXPECT_EQ(ds.points[0].records[0].fs_Hz, fs);
  }
}

std::string ErrorOf(const std::string& text) {
  const fs::path f = Temp("bad.uff");
  std::ofstream(f, std::ios::binary) << text;
  try {
    (void)ReadDataset(f.string());
  } catch (const DataError& e) {
    fs::remove(f);
    return e.what();
  }
  fs::remove(f);
  return "";
}

// Binary UFF58 keeps every frequency: tones that are evenly spaced only to rounding (a cumulative
// sum of 0.1 Hz steps) are written one by one, and come back bit for bit; real measured operating
// points (17-digit values) fit the ID lines.
TEST(UffWriter, BinaryKeepsEveryFrequencyAndMeasuredValuesFit) {
  Dataset ds;
  ds.hardware = "rig";
  MeasuredPoint p;
  p.id = "1500rpm";
  p.output_speed_rpm = 1499.8734512309871;
  p.mean_torque_Nm = 101.23456789012345;
  p.dynamic_torque_Nm = 9.876543210987654;
  p.clutch = "open";
  p.input_speed_rpm = 1440.480614309065;
  p.speed_ratio = 0.20062750243980287;
  double f = 0;
  for (int i = 0; i < 40; ++i) {
    f += 0.1;
    p.frequency_Hz.push_back(f);
    p.ttfrf.push_back(1.0 + 0.01 * i);
  }
  ds.points.push_back(p);
  const fs::path file = Temp("cumsum.uff");
  WriteDatasetUffBinary(ds, file.string());
  const Dataset back = ReadDataset(file.string());
  EXPECT_EQ(back.points[0].frequency_Hz, p.frequency_Hz);
  EXPECT_EQ(back.points[0].output_speed_rpm, p.output_speed_rpm);
  EXPECT_EQ(back.points[0].mean_torque_Nm, p.mean_torque_Nm);
  EXPECT_EQ(back.points[0].dynamic_torque_Nm, p.dynamic_torque_Nm);
  EXPECT_EQ(back.points[0].input_speed_rpm, p.input_speed_rpm);
  EXPECT_EQ(back.points[0].speed_ratio, p.speed_ratio);
  fs::remove(file);
}

TEST(UffReader, BadFilesAreRefusedNamingTheDatasetAndLine) {
  const auto one = [](int fn_type, int ord, int z_type, const std::string& data) {
    return "    -1\n    58\n" + Header58("rig", fn_type, 1, "T_out", "T_in", ord, 2, 1, 1.0, 1.0, 900, z_type) + data + "    -1\n";
  };
  const std::string good_data = "  1.00000E+00  2.00000E+00\n";
  EXPECT_EQ(ErrorOf(one(4, 2, 19, good_data)), "");
  const std::string f = Temp("bad.uff").string();
  EXPECT_EQ(ErrorOf(one(4, 3, 19, good_data)),
            f + ": dataset 1 (58 at line 2): line 9: record 7 field 1: ordinate data type 3 (2, 4, 5 or 6: real or complex, single or double)");
  EXPECT_EQ(ErrorOf(one(4, 2, 0, good_data)),
            f + ": dataset 1 (58 at line 2): no speed: give it as the z-axis value with record 11's data type 19 (rpm), or as "
                "rpm=... in ID line 4 after 'ttfit'");
  // time data: a time response over time, a channel one of a record's, both torques, speeds in
  // rpm, one sampling rate that agrees with the increment
  const auto over_time = [](int fn_type, const char* resp, double dx, const std::string& id4 = "NONE") {
    std::string h = Header58("rig", fn_type, 1, resp, "NONE", 2, 2, 1, 0.0, dx, 900, 19, 17);
    const size_t l4 = 3 * 81;  // ID line 4: the fourth of the 81-character lines
    h.replace(l4, 80, fmt::format("{:<80}", id4));
    return "    -1\n    58\n" + h + "  1.00000E+00  2.00000E+00\n    -1\n";
  };
  EXPECT_EQ(ErrorOf(one(1, 2, 19, good_data)),
            f + ": dataset 1 (58 at line 2): function type 1 over abscissa data type 18: time records are read as function type 1 "
                "(time response) over time (17)");
  EXPECT_EQ(ErrorOf(over_time(2, "T_in", 1e-3)),  // an auto-correlation of T_in is not a record
            f + ": dataset 1 (58 at line 2): function type 2 over abscissa data type 17: time records are read as function type 1 "
                "(time response) over time (17)");
  EXPECT_EQ(ErrorOf(over_time(1, "T_out", 1e-3)),
            f + ": point 900rpm record 1 (from dataset 1, 58 at line 2): no T_in (a time response with response T_in and one with T_out)");
  EXPECT_EQ(ErrorOf(over_time(1, "S_in", 1e-3)),  // Header58's ordinate: data type 13, Nm
            f + ": dataset 1 (58 at line 2): record 9: S_in has the ordinate data type 13 and unit 'Nm': speeds are read in rpm (data "
                "type 19, or the unit rpm)");
  EXPECT_EQ(ErrorOf(over_time(1, "T_in", 1e-3, "ttfit id=a rpm=900 Tm=0 Td=1 cl=locked rec=1 fs=2560")),
            f + ": dataset 1 (58 at line 2): ID lines 4-5: fs=2560 Hz disagrees with record 7's increment 0.001 s (1/increment = 1000 Hz)");
  EXPECT_EQ(ErrorOf(over_time(1, "T_in", 1e-320)),
            f + ": dataset 1 (58 at line 2): record 7 field 5: the increment 1e-320 s gives no sampling rate");
  {
    std::string h = Header58("rig", 0, 1, "TONES", "NONE", 2, 2, 1, 1.0, 1.0, 900, 19, 0);
    h.replace(3 * 81, 80, fmt::format("{:<80}", "ttfit id=a rpm=900 Tm=0 Td=1 cl=locked rec=7 fs=1000"));
    EXPECT_EQ(ErrorOf("    -1\n    58\n" + h + good_data + "    -1\n"),
              f + ": dataset 1 (58 at line 2): TONES of record 7, whose time data (T_in, T_out) do not come before it");
  }
  EXPECT_EQ(ErrorOf("    -1\n    58\n" + Header58("rig", 1, 1, "ACC1", "NONE", 2, 2, 1, 0.0, 1e-3, 900, 19, 17) + good_data + "    -1\n"),
            f + ": dataset 1 (58 at line 2): record 6 field 5: response 'ACC1': the channels of a time record are T_in, T_out, S_in and S_out");
  EXPECT_EQ(ErrorOf("    -1\n    58\n" + Header58("rig", 1, 1, "T_in", "NONE", 2, 2, 0, 0.0, 0.0, 900, 19, 17) +
                    "  0.00000E+00  1.00000E+00  1.00000E-03  2.00000E+00\n    -1\n"),
            f + ": dataset 1 (58 at line 2): record 7 field 3: a time record must be evenly sampled (spacing 1)");
  {
    std::string two_rates;
    for (const auto& [resp, dx] : {std::pair{"T_in", 1e-3}, std::pair{"T_out", 5e-4}}) {
      two_rates += "    -1\n    58\n" + Header58("rig", 1, 1, resp, "NONE", 2, 2, 1, 0.0, dx, 900, 19, 17) + good_data + "    -1\n";
    }
    EXPECT_EQ(ErrorOf(two_rates), f + ": dataset 2 (58 at line 17): sampled at 2000 Hz, the other channels of point 900rpm record 1 at 1000 Hz");
  }
  EXPECT_EQ(ErrorOf(one(4, 2, 19, "  1.00000E+00\n")),
            f + ": dataset 1 (58 at line 2): line 15: the dataset ends after 1 of 2 data values");
  EXPECT_EQ(ErrorOf(one(4, 2, 19, "  1.00000E+00  2.0000XE+00\n")),
            f + ": dataset 1 (58 at line 2): line 14: data value 2: '2.0000XE+00' is not a finite number");
  EXPECT_EQ(ErrorOf(one(4, 2, 19, "  1.00000E+00  0.00000E+00\n")),
            f + ": /points/900rpm/ttfrf[1]: value 0 must be > 0 (point 900rpm from dataset 1, 58 at line 2)");
  // a truncated file: the dataset's closing delimiter is missing
  const std::string whole = one(4, 2, 19, good_data);
  EXPECT_EQ(ErrorOf(whole.substr(0, whole.size() - 7)),
            f + ": dataset 1 (58 at line 2): line 14: the file ends without the dataset's closing '    -1' (truncated?)");
  // a count the file cannot hold is refused before anything is allocated for it
  std::string huge = whole;
  huge.replace(huge.find("         2         1"), 20, "2000000000         1");
  EXPECT_NE(ErrorOf(huge).find("line 15: the dataset ends after 2 of 2000000000 data values"), std::string::npos) << ErrorOf(huge);
  // the DC bin of other writers' FRFs
  const std::string dc = "    -1\n    58\n" + Header58("rig", 4, 1, "T_out", "T_in", 2, 2, 1, 0.0, 1.0, 900, 19) + good_data + "    -1\n";
  EXPECT_EQ(ErrorOf(dc), f + ": dataset 1 (58 at line 2): the first abscissa value is 0 Hz: ttfit's TTFRFs lie above 0 Hz (drop the "
                             "DC bin before the export)");
  EXPECT_EQ(ErrorOf("text before\n" + one(4, 2, 19, good_data)), f + ": line 1: text outside a dataset (expected the delimiter line '    -1')");
  EXPECT_EQ(ErrorOf("    -1\n    58\n" + Header58("rig", 4, 1, "T_out", "T_in", 2, 2, 1, 1.0, 1.0, 900, 19)),
            f + ": dataset 1 (58 at line 2): line 13: the file ends after 0 of 2 data values");
  EXPECT_EQ(ErrorOf(""), f + ": no dataset 58 in the file (a UFF58 file of FRFs)");
}

}  // namespace
}  // namespace ttfit::data
