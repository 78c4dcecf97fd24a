// The bad-input corpus (tests/bad_inputs/cases.tsv): every case runs through the real ttfit
// binary and must be refused with the CLI contract of docs/contributing.md — the expected exit
// code (2 bad input, 1 failed computation), ONE line "ttfit <cmd>: error: ..." matching the
// case's pattern, no control characters, and no output file left behind.
//
// Manifest columns (tab separated; '#' lines are comments):
//   id   setup   exit   pattern   arguments
// Placeholders in setup and arguments: {src} the project root, {in} tests/bad_inputs,
// {gen} a folder for generated inputs, {out} an empty folder that must stay empty.
// Setup steps (';' separated, or '-'):
//   text:NAME:CONTENT            write {gen}/NAME; CONTENT takes \n \r \t \\ \xHH escapes
//   repeat:NAME:HEAD:UNIT:N:TAIL write HEAD + UNIT x N + TAIL (escapes as above)
//   truncate:SRC:BYTES:NAME      the first BYTES bytes of {src}/SRC
//   flip:SRC:OFFSET:NAME         {src}/SRC with the byte at OFFSET inverted
//   h5:KIND:NAME                 a small HDF5 file broken in one way (see MakeHdf5)
#include "tests/cli/run_command.hpp"

#include <hdf5.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kSrc = TTFIT_SOURCE_DIR;
const std::string kIn = kSrc + "/tests/bad_inputs";

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

std::string ReplaceAll(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  return s;
}

std::string Unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 >= s.size()) {
      out.push_back(s[i]);
      continue;
    }
    const char n = s[++i];
    if (n == 'n') out.push_back('\n');
    else if (n == 'r') out.push_back('\r');
    else if (n == 't') out.push_back('\t');
    else if (n == '\\') out.push_back('\\');
    else if (n == 'x' && i + 2 < s.size() + 1) {
      out.push_back(static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back('\\');
      out.push_back(n);
    }
  }
  return out;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());  // NAME may name a file in a folder (a fake output folder)
  std::ofstream(path, std::ios::binary) << bytes;
}

// ---- HDF5 files broken in one way -------------------------------------------------------

void StrAttr(hid_t obj, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, v.empty() ? 1 : v.size());
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  std::string buf = v.empty() ? std::string(1, '\0') : v;
  H5Awrite(a, t, buf.data());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}

void NumAttr(hid_t obj, const char* name, double v) {
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(s);
}

void Array(hid_t g, const char* name, const std::vector<double>& v, hid_t type = H5T_IEEE_F64LE, int rank = 1) {
  hsize_t dims[2] = {v.size(), 1};
  if (rank == 2) dims[0] = v.size() / 2, dims[1] = 2;
  hid_t s = H5Screate_simple(rank, dims, nullptr);
  hid_t d = H5Dcreate2(g, name, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(s);
}

// KIND: extlink (a point that is a dangling external link), softlink (dangling soft link for
// ttfrf), nopoints (no /points group), emptypoints (/points without points), intdata (ttfrf
// as integers), matrix (ttfrf 2-D), noformat (no format attribute), version (version 7),
// record0 / recordfraction (a record number 0 / 1.5), tonephasenorecord (tone_phase_deg
// without record), tonephasenan / tonephaseshort (one phase NaN / one phase missing),
// ok (a valid file, for the positive checks).
void MakeHdf5(const std::string& kind, const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0) << path;
  if (kind != "noformat") StrAttr(f, "format", "ttfit-dataset");
  NumAttr(f, "version", kind == "version" ? 7 : 1);
  StrAttr(f, "hardware", "rig");
  if (kind != "nopoints") {
    hid_t pts = H5Gcreate2(f, "points", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (kind == "extlink") {
      H5Lcreate_external("missing_campaign.h5", "/points/p1", pts, "p1", H5P_DEFAULT, H5P_DEFAULT);
    } else if (kind != "emptypoints") {
      hid_t p = H5Gcreate2(pts, "p1", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      NumAttr(p, "output_speed_rpm", 750);
      NumAttr(p, "mean_torque_Nm", 150);
      NumAttr(p, "dynamic_torque_Nm", 10);
      StrAttr(p, "clutch", "locked");
      Array(p, "frequency_Hz", {1, 2, 3, 4});
      if (kind == "softlink") {
        H5Lcreate_soft("/points/p1/ttfrf_gone", p, "ttfrf", H5P_DEFAULT, H5P_DEFAULT);
      } else if (kind == "intdata") {
        Array(p, "ttfrf", {1, 2, 3, 4}, H5T_STD_I32LE);
      } else if (kind == "matrix") {
        Array(p, "ttfrf", {1, 2, 3, 4}, H5T_IEEE_F64LE, 2);
      } else {
        Array(p, "ttfrf", {1, 1.1, 1.2, 1.3});
      }
      const double nan = std::numeric_limits<double>::quiet_NaN();
      if (kind == "record0") Array(p, "record", {1, 1, 0, 2});
      if (kind == "recordfraction") Array(p, "record", {1, 1.5, 2, 2});
      if (kind == "tonephasenan" || kind == "tonephaseshort") Array(p, "record", {1, 1, 1, 1});
      if (kind == "record0" || kind == "recordfraction" || kind == "tonephasenorecord") {
        Array(p, "tone_phase_deg", {0, 90, 180, 270});
      }
      if (kind == "tonephasenan") Array(p, "tone_phase_deg", {0, nan, 180, 270});
      if (kind == "tonephaseshort") Array(p, "tone_phase_deg", {0, 90, 180});
      H5Gclose(p);
    }
    H5Gclose(pts);
  }
  H5Fclose(f);
}

void RunSetupStep(const std::string& step, const fs::path& gen) {
  const std::vector<std::string> a = Split(step, ':');
  if (a[0] == "text") {
    ASSERT_GE(a.size(), 3u) << step;
    std::string content = step.substr(a[0].size() + a[1].size() + 2);
    WriteBytes(gen / a[1], Unescape(content));
  } else if (a[0] == "repeat") {
    ASSERT_EQ(a.size(), 6u) << step;
    std::string s = Unescape(a[2]);
    const std::string unit = Unescape(a[3]);
    for (int i = 0, n = std::stoi(a[4]); i < n; ++i) s += unit;
    s += Unescape(a[5]);
    WriteBytes(gen / a[1], s);
  } else if (a[0] == "truncate") {
    ASSERT_EQ(a.size(), 4u) << step;
    WriteBytes(gen / a[3], ReadBytes(kSrc + "/" + a[1]).substr(0, std::stoul(a[2])));
  } else if (a[0] == "flip") {
    ASSERT_EQ(a.size(), 4u) << step;
    std::string b = ReadBytes(kSrc + "/" + a[1]);
    const size_t at = std::stoul(a[2]);
    ASSERT_LT(at, b.size()) << step;
    b[at] = static_cast<char>(~b[at]);
    WriteBytes(gen / a[3], b);
  } else if (a[0] == "h5") {
    ASSERT_EQ(a.size(), 3u) << step;
    MakeHdf5(a[1], gen / a[2]);
  } else {
    FAIL() << "unknown setup step " << step;
  }
}

struct Case {
  int line = 0;
  std::string id, setup, pattern, args;
  int exit_code = 0;
};

std::vector<Case> LoadCases() {
  std::ifstream in(kIn + "/cases.tsv");
  std::vector<Case> cases;
  std::string l;
  int n = 0;
  while (std::getline(in, l)) {
    ++n;
    if (l.empty() || l[0] == '#') continue;
    const auto f = Split(l, '\t');
    if (f.size() != 5) {
      ADD_FAILURE() << "cases.tsv:" << n << ": expected 5 tab-separated fields, got " << f.size();
      continue;
    }
    cases.push_back({n, f[0], f[1], f[3], f[4], std::stoi(f[2])});
  }
  return cases;
}

std::string Command(const std::string& args) {
  const auto words = Split(args, ' ');
  const std::string& w = words[0];
  if (w.empty() || w[0] == '-' || w == "bogus") return "ttfit";
  return "ttfit " + w;
}

TEST(BadInputs, EveryCaseIsRefusedWithOneClearLine) {
  const std::vector<Case> cases = LoadCases();
  ASSERT_GE(cases.size(), 80u);
  const fs::path root = fs::temp_directory_path() / ("ttfit_bad_inputs_" + std::to_string(::getpid()));
  fs::remove_all(root);
  std::set<std::string> ids;
  std::vector<std::string> commands(cases.size());
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    SCOPED_TRACE("cases.tsv:" + std::to_string(c.line) + ": " + c.id);
    ASSERT_TRUE(ids.insert(c.id).second) << "duplicate id";
    const fs::path gen = root / c.id / "gen", out = root / c.id / "out";
    fs::create_directories(gen);
    fs::create_directories(out);
    const auto fill = [&](std::string s) {
      s = ReplaceAll(s, "{src}", kSrc);
      s = ReplaceAll(s, "{in}", kIn);
      s = ReplaceAll(s, "{gen}", gen.string());
      return ReplaceAll(s, "{out}", out.string());
    };
    if (c.setup != "-") {
      for (const std::string& step : Split(fill(c.setup), ';')) RunSetupStep(step, gen);
    }
    commands[k] = "cd " + gen.string() + " && timeout 20 " + std::string(TTFIT_BINARY) + " " + fill(c.args) + " </dev/null";
  }
  // The cases are independent: run them on a few threads, then check them in order.
  std::vector<int> codes(cases.size());
  std::vector<std::string> texts(cases.size());
  std::atomic<size_t> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < 6; ++t) {
    pool.emplace_back([&] {
      for (size_t k = next++; k < cases.size(); k = next++) codes[k] = ttfit::testing::RunCommand(commands[k], &texts[k]);
    });
  }
  for (auto& th : pool) th.join();
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const std::string& text = texts[k];
    SCOPED_TRACE("cases.tsv:" + std::to_string(c.line) + ": " + c.id);
    EXPECT_EQ(codes[k], c.exit_code) << text;
    if (text.empty()) {
      ADD_FAILURE() << "no message";
      continue;
    }
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << "not one line: " << text;
    EXPECT_EQ(text.back(), '\n') << text;
    const std::string line = text.substr(0, text.find('\n'));
    const std::string prefix = Command(c.args) + ": error: ";
    EXPECT_EQ(line.rfind(prefix, 0), 0u) << "prefix '" << prefix << "' missing: " << line;
    for (unsigned char ch : line) {
      EXPECT_FALSE(ch < 0x20 || ch == 0x7f) << "control character " << int(ch) << " in: " << line;
    }
    const std::regex re(c.pattern);
    EXPECT_TRUE(std::regex_search(line, re)) << "pattern /" << c.pattern << "/ not in: " << line;
    std::vector<std::string> left;
    for (const auto& e : fs::recursive_directory_iterator(root / c.id / "out")) left.push_back(e.path().string());
    EXPECT_TRUE(left.empty()) << "output left behind: " << (left.empty() ? "" : left.front());
  }
  fs::remove_all(root);
}

// The good twins of corpus cases: CRLF files load like LF files, explicit records inline and as a
// test matrix give the same plan, and --process finds its resolution in the shipped records (it
// failed with a fixed default of 0.1 Hz).
TEST(BadInputs, CrlfFilesLoadAndProcessDefaultsFitTheRecords) {
  const fs::path dir = fs::temp_directory_path() / ("ttfit_good_inputs_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string bin = std::string(TTFIT_BINARY) + " ";
  std::string lf, crlf, text;
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "modes " + kIn + "/models/ok.yaml", &lf), 0) << lf;
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "modes " + kIn + "/models/crlf_ok.yaml", &crlf), 0) << crlf;
  EXPECT_EQ(lf, crlf);
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "plan " + kIn + "/plans/ok.yaml", &lf), 0) << lf;
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "plan " + kIn + "/plans/crlf_ok.yaml", &crlf), 0) << crlf;
  EXPECT_EQ(lf, crlf);
  // the twins of the records_* cases: inline records and their test matrix give the same CSV
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "plan " + kIn + "/plans/records_ok.yaml", &lf), 0) << lf;
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "plan " + kIn + "/plans/records_csv_ok.yaml", &crlf), 0) << crlf;
  EXPECT_EQ(lf, crlf);
  EXPECT_EQ(lf, ttfit::testing::ReadFile(kIn + "/plans/matrix_ok.csv"));
  const fs::path out = dir / "processed.csv";
  EXPECT_EQ(ttfit::testing::RunCommand(bin + "data convert " + kSrc + "/datasets/dyno_2dof.h5 " + out.string() +
                                           " --process --drop-records", &text), 0) << text;
  EXPECT_TRUE(fs::exists(out));
  // the processed FRF says which record played each tone, and with which phase
  const std::string csv = ReadBytes(out.string());
  EXPECT_NE(csv.find(",record,tone_phase_deg,"), std::string::npos) << csv.substr(0, 400);
  fs::remove_all(dir);
}

}  // namespace
