// MATLAB v7.3 import: the files are made here with the HDF5 API the way MATLAB writes them
// (512-byte user block, MATLAB_class attributes, column-major shapes), since MATLAB isn't here.
#include "data_test_util.hpp"

namespace ttfit::data::test {
namespace {

// Writes a MATLAB v7.3-like file; each variable is saved as a 1xn row vector (HDF5 shape (n,1))
// unless `column` lists it (nx1 -> HDF5 shape (1,n)).
void WriteMat(const std::string& path, const std::vector<std::pair<std::string, std::vector<double>>>& vars,
              const std::vector<std::string>& column = {}, const std::string& matlab_class = "double") {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  ASSERT_GE(H5Pset_userblock(fcpl, 512), 0);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const auto& [name, v] : vars) {
    const bool col = std::find(column.begin(), column.end(), name) != column.end();
    hsize_t dims[2] = {col ? 1 : v.size(), col ? v.size() : 1};
    hid_t space = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, matlab_class.size());
    hid_t as = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(d, "MATLAB_class", type, as, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, matlab_class.data());
    H5Aclose(a);
    H5Sclose(as);
    H5Tclose(type);
    H5Dclose(d);
    H5Sclose(space);
  }
  H5Fclose(f);
  H5Pclose(fcpl);
  // MATLAB's user block starts with a text header
  std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
  const std::string header = "MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 .";
  io.seekp(0);
  io.write(header.data(), static_cast<std::streamsize>(header.size()));
}

const char* const kSidecar =
    "id: 750rpm_150Nm\n"
    "output_speed_rpm: 750\n"
    "mean_torque_Nm: 150\n"
    "dynamic_torque_Nm: 10\n"
    "clutch: locked\n"
    "label: run 12\n"
    "hardware: three_stage_td\n";

TEST(MatImport, MapsTheLabVariablesExactly) {
  TempDir dir;
  const std::string mat = dir.File("FileName.mat");
  const std::vector<double> freq = LabFrequencies();
  const std::size_t n = freq.size();
  const std::vector<double> toti = Awkward(n, 0.05, 8, 11);
  const std::vector<double> phz = Awkward(n, -400, 10, 12);
  const std::vector<double> soti = Awkward(n, 0.1, 30, 13);
  const std::vector<double> coh = Awkward(n, 0, 1, 14);
  // other saved variables (tosi, Ti, ...) are not part of the ttfit dataset and are ignored
  WriteMat(mat, {{"freq", freq}, {"toti", toti}, {"phz_toti", phz}, {"soti", soti},
                 {"CohT", coh}, {"tosi", Awkward(n, 1, 2, 15)}, {"Ti", Awkward(n, 1, 2, 16)}},
           {"toti", "CohT"});  // toti and CohT saved as column vectors
  WriteText(mat + ".yaml", kSidecar);
  const Dataset d = ReadDataset(mat);
  EXPECT_EQ(d.hardware, "three_stage_td");
  ASSERT_EQ(d.points.size(), 1u);
  const MeasuredPoint& p = d.points[0];
  EXPECT_EQ(p.id, "750rpm_150Nm");
  EXPECT_EQ(p.output_speed_rpm, 750);
  EXPECT_EQ(p.mean_torque_Nm, 150);
  EXPECT_EQ(p.dynamic_torque_Nm, 10);
  EXPECT_EQ(p.clutch, "locked");
  EXPECT_EQ(p.label, "run 12");
  EXPECT_TRUE(SameVector(p.frequency_Hz, freq));
  EXPECT_TRUE(SameVector(p.ttfrf, toti));
  EXPECT_TRUE(SameVector(p.phase_deg, phz));
  EXPECT_TRUE(SameVector(p.speed_frf, soti));
  EXPECT_TRUE(SameVector(p.coherence, coh));

  // and it converts to HDF5 exactly
  WriteDataset(d, dir.File("out.h5"));
  ExpectSameDataset(d, ReadDataset(dir.File("out.h5")));
}

TEST(MatImport, OptionalVariablesMayBeAbsentAndIdDefaultsToFileStem) {
  TempDir dir;
  const std::string mat = dir.File("run_3.mat");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1.5, 2.5, 0.5}}});
  MatSidecar s;
  s.attributes.output_speed_rpm = 1000;
  s.attributes.clutch = "open";
  const Dataset d = ImportMat(mat, s);  // attributes as a function argument, no sidecar file
  EXPECT_EQ(d.hardware, "run_3");
  EXPECT_EQ(d.points.at(0).id, "run_3");
  EXPECT_EQ(d.points[0].clutch, "open");
  EXPECT_EQ(d.points[0].output_speed_rpm, 1000);
  EXPECT_TRUE(d.points[0].phase_deg.empty());
  EXPECT_TRUE(d.points[0].speed_frf.empty());
}

TEST(MatImport, SidecarIdDefaultsToStem) {
  TempDir dir;
  const std::string mat = dir.File("run_3.mat");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1.5, 2.5, 0.5}}});
  WriteText(mat + ".yaml", "output_speed_rpm: 1000\nmean_torque_Nm: 5\ndynamic_torque_Nm: 1\nclutch: open\n");
  const Dataset d = ReadDataset(mat);
  EXPECT_EQ(d.points.at(0).id, "run_3");
  EXPECT_TRUE(d.points[0].phase_deg.empty());
  EXPECT_TRUE(d.points[0].coherence.empty());
}

TEST(MatImport, ErrorsNameTheFileVariableOrKey) {
  TempDir dir;
  const std::string mat = dir.File("m.mat");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"phz_toti", {0, 0, 0}}});
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }),
            mat + ".yaml: file does not exist (importing " + mat +
                " needs this sidecar with output_speed_rpm, mean_torque_Nm, dynamic_torque_Nm, "
                "clutch)");
  WriteText(mat + ".yaml", "output_speed_rpm: 1000\nmean_torque_Nm: 5\nclutch: locked\n");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }), mat + ".yaml: missing key dynamic_torque_Nm");
  WriteText(mat + ".yaml", "output_speed_rpm: fast\nmean_torque_Nm: 5\ndynamic_torque_Nm: 1\nclutch: locked\n");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }),
            mat + ".yaml: line 1: key output_speed_rpm: value \"fast\" is not a number");
  WriteText(mat + ".yaml", "output_speed_rpm: 1\nmean_torque_Nm: 5\ndynamic_torque_Nm: 1\nclutch: slip\n");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }),
            mat + ".yaml: line 4: key clutch: unknown value \"slip\" (must be \"locked\" or \"open\")");
  WriteText(mat + ".yaml", "output_speed_rpm: 1\nmean_torque: 5\ndynamic_torque_Nm: 1\nclutch: open\n");
  EXPECT_NE(DataErrorOf([&] { ReadDataset(mat); }).find(mat + ".yaml: line 2: unknown key mean_torque (allowed: "),
            std::string::npos);
  WriteText(mat + ".yaml", "output_speed_rpm: 1\nmean_torque_Nm: 5\ndynamic_torque_Nm: 1\nclutch: open\n");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }), mat + ": variable toti: missing (the lab script saves it)");

  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1, -2, 1}}});
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }), mat + ": variable toti[1]: value -2 must be > 0");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1, 2}}});
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }),
            mat + ": variable toti: has 2 values but frequency_Hz has 3 (unequal lengths)");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1, 2, 3}}}, {}, "single");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(mat); }),
            mat + ": variable freq: MATLAB class \"single\" (expected a double vector)");
  WriteText(dir.File("v5.mat"), "MATLAB 5.0 MAT-file, not HDF5");
  WriteText(dir.File("v5.mat.yaml"), "output_speed_rpm: 1\nmean_torque_Nm: 5\ndynamic_torque_Nm: 1\nclutch: open\n");
  EXPECT_EQ(DataErrorOf([&] { ReadDataset(dir.File("v5.mat")); }),
            dir.File("v5.mat") + ": not a MATLAB v7.3 (HDF5) file; save it in MATLAB with save(..., '-v7.3')");
}

TEST(MatImport, MatrixVariableIsRejected) {
  TempDir dir;
  const std::string mat = dir.File("m.mat");
  WriteMat(mat, {{"freq", {1, 2, 3}}, {"toti", {1, 2, 3}}});
  {
    H5File f(mat);
    ASSERT_GE(H5Ldelete(f.id, "toti", H5P_DEFAULT), 0);
    hsize_t dims[2] = {2, 3};
    hid_t space = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f.id, "toti", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> v(6, 1.0);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(space);
  }
  MatSidecar s;
  s.attributes.id = "p";
  EXPECT_EQ(DataErrorOf([&] { ImportMat(mat, s); }),
            mat + ": /toti: must be a 1-D array (or 1xn / nx1), not of shape 2x3");
}

}  // namespace
}  // namespace ttfit::data::test
