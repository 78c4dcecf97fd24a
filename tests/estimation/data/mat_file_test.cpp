// MATLAB v7.3 variables (estimation/data/mat_file.hpp): every kind MatWriter writes reads back
// with its MATLAB dimensions, class and values (column-major matrices, char rows padded and
// unpadded, UTF-8 through UTF-16 with a character outside the BMP, MATLAB's empty arrays, laid
// out in HDF5 as MATLAB lays them out); the file carries MATLAB's header in the user block; names
// MATLAB cannot hold and a missing variable are errors.
#include "estimation/data/dataset.hpp"
#include "estimation/data/mat_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <unistd.h>
#include <vector>

namespace ttfit::data {
namespace {

namespace fs = std::filesystem;

fs::path TempMat(const std::string& name) {
  return fs::temp_directory_path() / ("ttfit_matfile_" + std::to_string(::getpid()) + "_" + name + ".mat");
}

TEST(MatFile, EveryKindReadsBackWithItsDimensionsClassAndValues) {
  const fs::path p = TempMat("kinds");
  {
    MatWriter m(p.string(), p.string());
    m.Row("row", {1, 2, 3});
    m.Column("col", {4.5, -1e-300, std::nan("")});
    m.Scalar("one", 0.1);
    m.Matrix("mat", 2, 3, {11, 21, 12, 22, 13, 23});  // column-major: mat(i, j) = 10 i + j
    m.Text("unit", "Nm/\u00b0 \U0001F600");              // a degree sign and a character beyond the BMP
    m.TextRows("names", {"shaft.stiffness", "a", "damper_fric.torque[2]"});
    m.Text("blank", "");
    m.TextRows("blanks", {"", "", ""});
    m.Column("none", {});
    m.Close();
  }
  std::ifstream in(p, std::ios::binary);
  std::string head(520, '\0');
  in.read(head.data(), 520);
  EXPECT_EQ(head.rfind("MATLAB 7.3 MAT-file", 0), 0u);
  EXPECT_EQ(head.substr(124, 4), std::string("\x00\x02IM", 4));
  EXPECT_EQ(head.substr(512, 8), std::string("\x89HDF\r\n\x1a\n", 8));

  EXPECT_EQ(MatVariableNames(p.string()),
            (std::vector<std::string>{"blank", "blanks", "col", "mat", "names", "none", "one", "row", "unit"}));
  const MatVariable row = ReadMatVariable(p.string(), "row");
  EXPECT_EQ(row.matlab_class, "double");
  EXPECT_EQ(row.rows, 1u);
  EXPECT_EQ(row.cols, 3u);
  EXPECT_EQ(row.numbers, (std::vector<double>{1, 2, 3}));
  const MatVariable col = ReadMatVariable(p.string(), "col");
  EXPECT_EQ(col.rows, 3u);
  EXPECT_EQ(col.cols, 1u);
  EXPECT_EQ(col.numbers[0], 4.5);
  EXPECT_EQ(col.numbers[1], -1e-300);
  EXPECT_TRUE(std::isnan(col.numbers[2]));
  EXPECT_EQ(ReadMatVariable(p.string(), "one").numbers, std::vector<double>{0.1});
  const MatVariable mat = ReadMatVariable(p.string(), "mat");
  EXPECT_EQ(mat.rows, 2u);
  EXPECT_EQ(mat.cols, 3u);
  for (size_t i = 0; i < 2; ++i) {
    for (size_t j = 0; j < 3; ++j) EXPECT_EQ(mat.numbers[j * 2 + i], 10.0 * static_cast<double>(i + 1) + static_cast<double>(j + 1));
  }
  const MatVariable unit = ReadMatVariable(p.string(), "unit");
  EXPECT_EQ(unit.matlab_class, "char");
  EXPECT_EQ(unit.rows, 1u);
  EXPECT_EQ(unit.cols, 7u);  // "Nm/", the degree sign, a blank and a surrogate pair (2): UTF-16 code units, as MATLAB counts
  EXPECT_EQ(unit.texts, std::vector<std::string>{"Nm/\u00b0 \U0001F600"});
  const MatVariable names = ReadMatVariable(p.string(), "names");
  EXPECT_EQ(names.rows, 3u);
  EXPECT_EQ(names.cols, 21u);  // the longest name; the others padded with blanks
  EXPECT_EQ(names.texts, (std::vector<std::string>{"shaft.stiffness", "a", "damper_fric.torque[2]"}));
  // empty arrays: '' is 0 x 0, three empty texts 3 x 0, an empty column 0 x 1
  const std::vector<std::tuple<const char*, size_t, size_t, const char*>> empties = {
      {"blank", 0, 0, "char"}, {"blanks", 3, 0, "char"}, {"none", 0, 1, "double"}};
  for (const auto& [var, rows, cols, cls] : empties) {
    const MatVariable e = ReadMatVariable(p.string(), var);
    EXPECT_EQ(e.rows, rows) << var;
    EXPECT_EQ(e.cols, cols) << var;
    EXPECT_EQ(e.matlab_class, cls) << var;
    EXPECT_TRUE(e.numbers.empty()) << var;
    EXPECT_EQ(e.texts, std::vector<std::string>(std::string(cls) == "char" ? rows : 0, "")) << var;
  }
  // as MATLAB (and matio, hdf5storage) lay them out in HDF5: a 1-D uint64 dataset [rows cols] with
  // MATLAB_empty, and MATLAB_class a fixed-length ASCII string
  {
    const hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, "none", H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    EXPECT_EQ(H5Sget_simple_extent_ndims(space), 1);
    H5Sget_simple_extent_dims(space, dims, nullptr);
    EXPECT_EQ(dims[0], 2u);
    const hid_t type = H5Dget_type(d);
    EXPECT_TRUE(H5Tequal(type, H5T_STD_U64LE) > 0);
    EXPECT_TRUE(H5Aexists(d, "MATLAB_empty") > 0);
    const hid_t a = H5Aopen(d, "MATLAB_class", H5P_DEFAULT);
    const hid_t at = H5Aget_type(a);
    EXPECT_EQ(H5Tget_cset(at), H5T_CSET_ASCII);
    EXPECT_EQ(H5Tget_size(at), 6u);  // "double"
    H5Tclose(at);
    H5Aclose(a);
    H5Tclose(type);
    H5Sclose(space);
    H5Dclose(d);
    // a matrix: HDF5 dimensions reversed (MATLAB's column-major data as it is)
    const hid_t md = H5Dopen2(f, "mat", H5P_DEFAULT);
    const hid_t ms = H5Dget_space(md);
    H5Sget_simple_extent_dims(ms, dims, nullptr);
    EXPECT_EQ(dims[0], 3u);
    EXPECT_EQ(dims[1], 2u);
    H5Sclose(ms);
    H5Dclose(md);
    H5Fclose(f);
  }
  try {
    ReadMatVariable(p.string(), "missing");
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": no variable missing");
  }
  fs::remove(p);
}

TEST(MatFile, NamesMatlabCannotHoldAndWrongSizesAreRefused) {
  const fs::path p = TempMat("names");
  MatWriter m(p.string(), p.string());
  for (const char* bad : {"", "1x", "a.b", "has space", "x-y"}) EXPECT_THROW(m.Row(bad, {1}), std::logic_error) << bad;
  EXPECT_THROW(m.Row(std::string(64, 'a'), {1}), std::logic_error);
  EXPECT_NO_THROW(m.Row(std::string(63, 'a'), {1}));
  EXPECT_THROW(m.Matrix("m", 2, 2, {1, 2, 3}), std::logic_error);
  m.Close();
  fs::remove(p);
}

TEST(MatFile, AFileThatIsNotHdf5IsABadInput) {
  const fs::path p = TempMat("text");
  std::ofstream(p) << "not a mat file\n";
  try {
    ReadMatVariable(p.string(), "x");
    ADD_FAILURE() << "no error";
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": not a MATLAB v7.3 (HDF5) file");
  }
  fs::remove(p);
}

}  // namespace
}  // namespace ttfit::data
