// Shared fixtures for the dataset tests: temp dirs, a sample dataset with awkward values, exact
// (bitwise) comparison, and raw HDF5 helpers that corrupt valid files.
#pragma once

#include "estimation/data/dataset.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace ttfit::data::test {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string("ttfit_data_") + (info ? info->test_suite_name() : "x") + "_" +
                       (info ? info->name() : "y");
    for (char& c : name) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
    }
    path_ = fs::temp_directory_path() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline ::testing::AssertionResult SameVector(const std::vector<double>& a,
                                             const std::vector<double>& b) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  }
  if (!a.empty() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) != 0) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!SameBits(a[i], b[i])) {
        return ::testing::AssertionFailure() << "element " << i << ": " << a[i] << " vs " << b[i];
      }
    }
  }
  return ::testing::AssertionSuccess();
}

inline ::testing::AssertionResult SameOpt(const std::optional<double>& a,
                                          const std::optional<double>& b) {
  if (a.has_value() != b.has_value()) return ::testing::AssertionFailure() << "presence differs";
  if (a && !SameBits(*a, *b)) return ::testing::AssertionFailure() << *a << " vs " << *b;
  return ::testing::AssertionSuccess();
}

// Every field equal, doubles compared bit for bit.
inline void ExpectSameDataset(const Dataset& a, const Dataset& b, bool with_records = true) {
  EXPECT_EQ(a.hardware, b.hardware);
  EXPECT_EQ(a.description, b.description);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t p = 0; p < a.points.size(); ++p) {
    const MeasuredPoint& x = a.points[p];
    const MeasuredPoint& y = b.points[p];
    SCOPED_TRACE("point " + x.id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_TRUE(SameBits(x.output_speed_rpm, y.output_speed_rpm));
    EXPECT_TRUE(SameBits(x.mean_torque_Nm, y.mean_torque_Nm));
    EXPECT_TRUE(SameBits(x.dynamic_torque_Nm, y.dynamic_torque_Nm));
    EXPECT_EQ(x.clutch, y.clutch);
    EXPECT_TRUE(SameOpt(x.input_speed_rpm, y.input_speed_rpm));
    EXPECT_TRUE(SameOpt(x.speed_ratio, y.speed_ratio));
    EXPECT_EQ(x.excitation, y.excitation);
    EXPECT_EQ(x.label, y.label);
    EXPECT_EQ(x.processing, y.processing);
    EXPECT_TRUE(SameVector(x.frequency_Hz, y.frequency_Hz));
    EXPECT_TRUE(SameVector(x.ttfrf, y.ttfrf));
    EXPECT_TRUE(SameVector(x.phase_deg, y.phase_deg));
    EXPECT_TRUE(SameVector(x.coherence, y.coherence));
    EXPECT_TRUE(SameVector(x.speed_frf, y.speed_frf));
    EXPECT_EQ(x.record, y.record);
    EXPECT_TRUE(SameVector(x.tone_phase_deg, y.tone_phase_deg));
    if (!with_records) continue;
    ASSERT_EQ(x.records.size(), y.records.size());
    for (std::size_t r = 0; r < x.records.size(); ++r) {
      const RawRecord& u = x.records[r];
      const RawRecord& v = y.records[r];
      SCOPED_TRACE("record " + u.name);
      EXPECT_EQ(u.name, v.name);
      EXPECT_TRUE(SameBits(u.fs_Hz, v.fs_Hz));
      EXPECT_TRUE(SameVector(u.tones_Hz, v.tones_Hz));
      EXPECT_TRUE(SameVector(u.phases_deg, v.phases_deg));
      EXPECT_TRUE(SameVector(u.t_in_Nm, v.t_in_Nm));
      EXPECT_TRUE(SameVector(u.t_out_Nm, v.t_out_Nm));
      EXPECT_TRUE(SameVector(u.s_in_rpm, v.s_in_rpm));
      EXPECT_TRUE(SameVector(u.s_out_rpm, v.s_out_rpm));
    }
  }
}

// The lab's tone grid (dissertation A.1): (1:15)/5, 4:7, (40:60)/5, 13:20, 22:2:100.
inline std::vector<double> LabFrequencies() {
  std::vector<double> f;
  for (int k = 1; k <= 15; ++k) f.push_back(k / 5.0);
  for (int k = 4; k <= 7; ++k) f.push_back(k);
  for (int k = 40; k <= 60; ++k) f.push_back(k / 5.0);
  for (int k = 13; k <= 20; ++k) f.push_back(k);
  for (int k = 22; k <= 100; k += 2) f.push_back(k);
  return f;
}

// Values with awkward binary representations: random doubles keep all 53 mantissa bits busy.
inline std::vector<double> Awkward(std::size_t n, double lo, double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> v(n);
  for (double& x : v) x = u(rng);
  return v;
}

// Two points in non-alphabetical order with different optional columns, plus tricky strings.
inline Dataset SampleDataset() {
  Dataset d;
  d.hardware = "one_stage_td";
  d.description = "bench 3, \"ramp\" campaign\nsecond line\twith tab \\ backslash";
  MeasuredPoint a;
  a.id = "z_1500rpm";
  a.output_speed_rpm = 1500;
  a.mean_torque_Nm = 150.1;
  a.dynamic_torque_Nm = 1.0 / 3.0;
  a.clutch = "locked";
  a.frequency_Hz = LabFrequencies();
  const std::size_t n = a.frequency_Hz.size();
  a.ttfrf = Awkward(n, 1e-3, 20, 1);
  a.ttfrf[0] = 4.9406564584124654e-324;  // smallest denormal, still > 0
  a.ttfrf[1] = 1e300;
  a.phase_deg = Awkward(n, -540, 180, 2);
  a.phase_deg[0] = -0.0;
  a.coherence = Awkward(n, 0, 1, 3);
  a.coherence[0] = 0;
  a.coherence[1] = 1;
  // played as tri-tones (records 1..30, three neighbouring tones each) with awkward phases
  for (std::size_t i = 0; i < n; ++i) a.record.push_back(static_cast<int>(i / 3) + 1);
  a.tone_phase_deg = Awkward(n, -180, 360, 7);
  a.tone_phase_deg[0] = -0.0;
  a.tone_phase_deg[1] = 4.9406564584124654e-324;
  a.label = "ramp, \"fast\"";
  a.excitation = "";  // present but empty
  d.points.push_back(a);

  MeasuredPoint b;
  b.id = "a 750rpm";
  b.output_speed_rpm = 750.25;
  b.mean_torque_Nm = -20;
  b.dynamic_torque_Nm = 10;
  b.clutch = "open";
  b.input_speed_rpm = 1234.5678901234567;
  b.speed_ratio = 0.6078;
  b.frequency_Hz = Awkward(7, 0.1, 100, 4);
  std::sort(b.frequency_Hz.begin(), b.frequency_Hz.end());
  b.ttfrf = Awkward(7, 0.01, 3, 5);
  b.speed_frf = Awkward(7, 0, 50, 6);
  b.record = {7, 3, 2147483647, 1, 2, 4, 3};  // grouping without phases, any order
  b.excitation = "multisine";
  b.processing = "window=hann df_Hz=0.25 overlap=0.5";
  d.points.push_back(b);

  MeasuredPoint c;
  c.id = "#10";
  c.output_speed_rpm = 0.1;
  c.mean_torque_Nm = 0.2;
  c.dynamic_torque_Nm = 0.30000000000000004;
  c.frequency_Hz = {0.1, 0.2, 0.30000000000000004};
  c.ttfrf = {1.0000000000000002, 0.9999999999999999, 2.2250738585072014e-308};
  d.points.push_back(c);
  return d;
}

inline RawRecord SampleRecord(const std::string& name, std::size_t m, bool speeds, unsigned seed) {
  RawRecord r;
  r.name = name;
  r.fs_Hz = 512;
  r.tones_Hz = {1.2, 7.0, 33.4};
  r.phases_deg = Awkward(3, -180, 180, seed);
  r.t_in_Nm = Awkward(m, -10, 10, seed + 1);
  r.t_out_Nm = Awkward(m, -10, 10, seed + 2);
  if (speeds) {
    r.s_in_rpm = Awkward(m, 700, 800, seed + 3);
    r.s_out_rpm = Awkward(m, 700, 800, seed + 4);
  }
  return r;
}

// Message of the DataError thrown by f (fails the test if none or another type is thrown).
template <class F>
std::string DataErrorOf(F&& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected DataError, got other exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected DataError, nothing thrown";
  return {};
}

// ---- raw HDF5 helpers for corrupting files -------------------------------------------------

struct H5File {
  explicit H5File(const std::string& path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    id = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(id, 0) << path;
  }
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
  hid_t id = -1;
};

// Replaces dataset `path` by a 1-D float64 dataset holding `values`.
inline void ReplaceDataset(const std::string& file, const std::string& path,
                           const std::vector<double>& values) {
  H5File f(file);
  if (H5Lexists(f.id, path.c_str(), H5P_DEFAULT) > 0) {
    ASSERT_GE(H5Ldelete(f.id, path.c_str(), H5P_DEFAULT), 0);
  }
  hsize_t dims[1] = {values.size()};
  hid_t space = H5Screate_simple(1, dims, nullptr);
  hid_t d = H5Dcreate2(f.id, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                       H5P_DEFAULT);
  ASSERT_GE(d, 0) << path;
  if (!values.empty()) {
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  }
  H5Dclose(d);
  H5Sclose(space);
}

inline void DeleteAttr(const std::string& file, const std::string& obj, const std::string& name) {
  H5File f(file);
  ASSERT_GE(H5Adelete_by_name(f.id, obj.c_str(), name.c_str(), H5P_DEFAULT), 0) << obj << " " << name;
}

inline void SetDoubleAttr(const std::string& file, const std::string& obj, const std::string& name,
                          double value) {
  H5File f(file);
  if (H5Aexists_by_name(f.id, obj.c_str(), name.c_str(), H5P_DEFAULT) > 0) {
    ASSERT_GE(H5Adelete_by_name(f.id, obj.c_str(), name.c_str(), H5P_DEFAULT), 0);
  }
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate_by_name(f.id, obj.c_str(), name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                              H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), 0);
  H5Aclose(a);
  H5Sclose(space);
}

inline void SetStringAttr(const std::string& file, const std::string& obj, const std::string& name,
                          const std::string& value) {
  H5File f(file);
  if (H5Aexists_by_name(f.id, obj.c_str(), name.c_str(), H5P_DEFAULT) > 0) {
    ASSERT_GE(H5Adelete_by_name(f.id, obj.c_str(), name.c_str(), H5P_DEFAULT), 0);
  }
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size());
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate_by_name(f.id, obj.c_str(), name.c_str(), type, space, H5P_DEFAULT,
                              H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, type, value.data()), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

}  // namespace ttfit::data::test
