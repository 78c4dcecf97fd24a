// MATLAB v7.3 variables written and read back (mat_file.hpp).
#include "estimation/data/mat_file.hpp"

#include "estimation/data/dataset.hpp"
#include "estimation/data/h5_util.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <ctime>
#include <fstream>
#include <mutex>

namespace ttfit::data {
namespace {

using h5::Ctx;
using h5::Handle;

// UTF-8 to UTF-16 code units (a malformed byte becomes U+FFFD).
std::vector<std::uint16_t> Utf16(const std::string& s) {
  std::vector<std::uint16_t> out;
  for (size_t i = 0; i < s.size();) {
    const auto b = static_cast<unsigned char>(s[i]);
    const int n = b < 0x80 ? 1 : (b >> 5) == 0x6 ? 2 : (b >> 4) == 0xe ? 3 : (b >> 3) == 0x1e ? 4 : 0;
    char32_t cp = 0xfffd;
    if (n == 1) {
      cp = b;
    } else if (n > 1 && i + static_cast<size_t>(n) <= s.size()) {
      cp = b & (0x7f >> n);
      bool ok = true;
      for (int k = 1; k < n && ok; ++k) {
        const auto c = static_cast<unsigned char>(s[i + static_cast<size_t>(k)]);
        ok = (c & 0xc0) == 0x80;
        cp = (cp << 6) | (c & 0x3f);
      }
      if (!ok || cp > 0x10ffff) cp = 0xfffd;
    }
    i += n > 0 && i + static_cast<size_t>(n) <= s.size() ? static_cast<size_t>(n) : 1;
    if (cp >= 0x10000) {
      cp -= 0x10000;
      out.push_back(static_cast<std::uint16_t>(0xd800 + (cp >> 10)));
      out.push_back(static_cast<std::uint16_t>(0xdc00 + (cp & 0x3ff)));
    } else {
      out.push_back(static_cast<std::uint16_t>(cp));
    }
  }
  return out;
}

std::string Utf8(const std::vector<std::uint16_t>& u) {
  std::string out;
  for (size_t i = 0; i < u.size(); ++i) {
    char32_t cp = u[i];
    if (cp >= 0xd800 && cp < 0xdc00 && i + 1 < u.size() && u[i + 1] >= 0xdc00 && u[i + 1] < 0xe000) {
      cp = 0x10000 + ((cp - 0xd800) << 10) + (u[++i] - 0xdc00);
    }
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xc0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3f));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xe0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (cp & 0x3f));
    } else {
      out += static_cast<char>(0xf0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (cp & 0x3f));
    }
  }
  return out;
}

// MATLAB's 128-byte header in the user block: text (116 bytes, space-padded), subsystem data
// offset (8 bytes), version 0x0200 and the endian indicator "IM" (little-endian).
void WriteMatHeader(const std::string& file, const std::string& name) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("{}: cannot reopen to write the MATLAB header", name));
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%a %b %d %H:%M:%S %Y", std::gmtime(&now));
  std::string text = fmt::format("MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: {} HDF5 schema 1.00 .", date);
  text.resize(116, ' ');
  std::string header = text + std::string(8, ' ');
  header += std::string("\x00\x02", 2);
  header += "IM";
  f.seekp(0);
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (!f.flush()) throw std::runtime_error(fmt::format("{}: cannot write the MATLAB header", name));
}

// MATLAB_class as MATLAB writes it: a fixed-length ASCII string of the name's length.
void WriteClassAttr(const Ctx& c, hid_t obj, const std::string& where, const std::string& value) {
  Handle type = h5::Check(c, H5Tcopy(H5T_C_S1), H5Tclose, where, "copy string type");
  h5::CheckErr(c, H5Tset_size(type, value.size()), where, "set string size");
  h5::CheckErr(c, H5Tset_strpad(type, H5T_STR_NULLTERM), where, "set string padding");
  h5::CheckErr(c, H5Tset_cset(type, H5T_CSET_ASCII), where, "set string charset");
  Handle space = h5::Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
  Handle attr = h5::Check(c, H5Acreate2(obj, "MATLAB_class", type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, where,
                          "create attribute MATLAB_class");
  h5::CheckErr(c, H5Awrite(attr, type, value.data()), where, "write attribute MATLAB_class");
}

}  // namespace

struct MatWriter::Impl {
  std::unique_lock<std::recursive_mutex> lock{h5::LibraryMutex()};
  std::string file;
  Ctx c;
  Handle f;
  bool closed = false;

  // A root dataset of MATLAB dimensions rows x cols (HDF5: cols, rows) and its class; an empty
  // array (no element) as MATLAB writes it: the dimensions [rows cols] as a 1-D uint64 dataset,
  // with MATLAB_empty 1.
  void Write(const std::string& var, std::size_t rows, std::size_t cols, hid_t file_type, hid_t mem_type, const void* data,
             const char* matlab_class, bool empty) {
    const std::string where = "/" + var;
    if (var.empty() || var.size() > 63 || !std::isalpha(static_cast<unsigned char>(var[0])) ||
        !std::all_of(var.begin(), var.end(), [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; })) {
      throw std::logic_error(fmt::format("{}: '{}' is not a MATLAB variable name", c.file, var));
    }
    const std::uint64_t shape[2] = {rows, cols};
    hsize_t dims[2] = {empty ? 2 : cols, rows};
    Handle space = h5::Check(c, H5Screate_simple(empty ? 1 : 2, dims, nullptr), H5Sclose, where, "create dataspace");
    Handle dset = h5::Check(c, H5Dcreate2(f, var.c_str(), empty ? H5T_STD_U64LE : file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            H5Dclose, where, "create dataset");
    h5::CheckErr(c, H5Dwrite(dset, empty ? H5T_NATIVE_UINT64 : mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, empty ? shape : data), where,
                 "write dataset");
    WriteClassAttr(c, dset, where, matlab_class);
    if (std::string(matlab_class) == "char" && !empty) {
      Handle s = h5::Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
      Handle a = h5::Check(c, H5Acreate2(dset, "MATLAB_int_decode", H5T_STD_I32LE, s, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, where,
                           "create attribute MATLAB_int_decode");
      const std::int32_t two = 2;
      h5::CheckErr(c, H5Awrite(a, H5T_NATIVE_INT32, &two), where, "write attribute MATLAB_int_decode");
    }
    if (empty) {
      Handle s = h5::Check(c, H5Screate(H5S_SCALAR), H5Sclose, where, "create dataspace");
      Handle a = h5::Check(c, H5Acreate2(dset, "MATLAB_empty", H5T_STD_U8LE, s, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, where,
                           "create attribute MATLAB_empty");
      const std::uint8_t one = 1;
      h5::CheckErr(c, H5Awrite(a, H5T_NATIVE_UINT8, &one), where, "write attribute MATLAB_empty");
    }
  }
  void Doubles(const std::string& var, std::size_t rows, std::size_t cols, const std::vector<double>& v) {
    if (v.size() != rows * cols) throw std::logic_error(fmt::format("{}: /{}: {} values for {} x {}", c.file, var, v.size(), rows, cols));
    Write(var, rows, cols, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data(), "double", v.empty());
  }
};

MatWriter::MatWriter(const std::string& file, std::string name) : impl_(std::make_unique<Impl>()) {
  h5::SilenceErrors();
  impl_->file = file;
  impl_->c = Ctx{std::move(name)};
  Handle fcpl = h5::Check(impl_->c, H5Pcreate(H5P_FILE_CREATE), H5Pclose, "/", "create file property list");
  h5::CheckErr(impl_->c, H5Pset_userblock(fcpl, 512), "/", "set the 512-byte user block");
  impl_->f = h5::Check(impl_->c, H5Fcreate(file.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), H5Fclose, "/", "create file");
}

MatWriter::~MatWriter() = default;

void MatWriter::Row(const std::string& var, const std::vector<double>& v) { impl_->Doubles(var, 1, v.size(), v); }
void MatWriter::Column(const std::string& var, const std::vector<double>& v) { impl_->Doubles(var, v.size(), 1, v); }
void MatWriter::Scalar(const std::string& var, double v) { impl_->Doubles(var, 1, 1, {v}); }
void MatWriter::Matrix(const std::string& var, std::size_t rows, std::size_t cols, const std::vector<double>& column_major) {
  impl_->Doubles(var, rows, cols, column_major);
}

void MatWriter::Text(const std::string& var, const std::string& utf8) {
  TextRows(var, utf8.empty() ? std::vector<std::string>{} : std::vector<std::string>{utf8});  // '' is 0 x 0 in MATLAB
}

void MatWriter::TextRows(const std::string& var, const std::vector<std::string>& utf8) {
  std::vector<std::vector<std::uint16_t>> rows;
  std::size_t width = 0;
  for (const auto& s : utf8) {
    rows.push_back(Utf16(s));
    width = std::max(width, rows.back().size());
  }
  const std::size_t m = rows.size();
  std::vector<std::uint16_t> data(m * width, u' ');
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t l = 0; l < rows[i].size(); ++l) data[l * m + i] = rows[i][l];  // column-major
  }
  // no character: MATLAB's m x 0 (0 x 0 for no text at all)
  impl_->Write(var, m, width, H5T_STD_U16LE, H5T_NATIVE_UINT16, data.data(), "char", m == 0 || width == 0);
}

void MatWriter::Close() {
  if (impl_->closed) return;
  impl_->closed = true;
  if (!impl_->f.Close()) throw std::runtime_error(fmt::format("{}: cannot close", impl_->c.file));
  WriteMatHeader(impl_->file, impl_->c.file);
}

// ---- reading ---------------------------------------------------------------------------------

namespace {

Handle OpenMat(const Ctx& c, const std::string& path) {
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw DataError(fmt::format("{}: not a MATLAB v7.3 (HDF5) file", path));
  }
  return h5::Check(c, H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "/", "open file");
}

MatVariable ReadInProcess(const std::string& path, const std::string& var) {
  h5::SilenceErrors();
  Ctx c{path, true};
  Handle f = OpenMat(c, path);
  const std::string where = "/" + var;
  if (!h5::LinkExists(c, f, "", var)) throw DataError(fmt::format("{}: no variable {}", path, var));
  Handle d = h5::Check(c, H5Dopen2(f, var.c_str(), H5P_DEFAULT), H5Dclose, where, "open dataset (a variable that is not an array?)");
  MatVariable out;
  out.matlab_class = h5::AttrExists(c, d, where, "MATLAB_class") ? h5::ReadStringAttr(c, d, where, "MATLAB_class") : "";
  Handle space = h5::Check(c, H5Dget_space(d), H5Sclose, where, "get dataspace");
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_ndims(space);
  if (h5::AttrExists(c, d, where, "MATLAB_empty")) {
    // the dimensions of an empty array, [rows cols] (1-D as MATLAB writes it; 2-D accepted)
    if (rank < 1 || rank > 2) throw DataError(fmt::format("{}: variable {}: an empty array's dimensions are not a vector", path, var));
    H5Sget_simple_extent_dims(space, dims, nullptr);
    const std::size_t n = static_cast<std::size_t>(rank == 1 ? dims[0] : dims[0] * dims[1]);
    if (n != 2) throw DataError(fmt::format("{}: variable {}: an empty array with {} dimensions (2 are read)", path, var, n));
    std::uint64_t shape[2] = {0, 0};
    h5::CheckErr(c, H5Dread(d, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, shape), where, "read dataset");
    out.rows = static_cast<std::size_t>(shape[0]);
    out.cols = static_cast<std::size_t>(shape[1]);
    if (out.matlab_class == "char") out.texts.assign(out.rows, "");
    return out;
  }
  if (rank != 2) throw DataError(fmt::format("{}: variable {}: not a 2-D MATLAB array", path, var));
  H5Sget_simple_extent_dims(space, dims, nullptr);
  const std::size_t n = static_cast<std::size_t>(dims[0] * dims[1]);
  out.cols = static_cast<std::size_t>(dims[0]);
  out.rows = static_cast<std::size_t>(dims[1]);
  if (out.matlab_class == "char") {
    std::vector<std::uint16_t> u(n);
    h5::CheckErr(c, H5Dread(d, H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, u.data()), where, "read dataset");
    for (std::size_t i = 0; i < out.rows; ++i) {
      std::vector<std::uint16_t> row;
      for (std::size_t l = 0; l < out.cols; ++l) row.push_back(u[l * out.rows + i]);
      while (!row.empty() && row.back() == u' ') row.pop_back();
      out.texts.push_back(Utf8(row));
    }
  } else if (out.matlab_class == "double") {
    out.numbers.resize(n);
    h5::CheckErr(c, H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.numbers.data()), where, "read dataset");
  } else {
    throw DataError(fmt::format("{}: variable {}: MATLAB class '{}' (double and char are read)", path, var, out.matlab_class));
  }
  return out;
}

std::vector<std::string> NamesInProcess(const std::string& path) {
  h5::SilenceErrors();
  Ctx c{path, true};
  Handle f = OpenMat(c, path);
  Handle root = h5::Check(c, H5Gopen2(f, "/", H5P_DEFAULT), H5Gclose, "/", "open the root group");
  std::vector<std::string> names = h5::ChildNames(c, root, "/");
  std::sort(names.begin(), names.end());
  return names;
}

void NamesDiscarded(const std::string& path) { (void)NamesInProcess(path); }

}  // namespace

MatVariable ReadMatVariable(const std::string& path, const std::string& var) {
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::PreflightRead(path, &NamesDiscarded);
  return ReadInProcess(path, var);
}

std::vector<std::string> MatVariableNames(const std::string& path) {
  const std::lock_guard<std::recursive_mutex> lock(h5::LibraryMutex());
  h5::PreflightRead(path, &NamesDiscarded);
  return NamesInProcess(path);
}

}  // namespace ttfit::data
