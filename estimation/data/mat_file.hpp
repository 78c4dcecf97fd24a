// MATLAB v7.3 files variable by variable: the writer behind the dataset export (the lab's
// layout) and the fit results (fit.mat), and a reader of what it writes. A v7.3 file is HDF5
// behind a 512-byte user block holding MATLAB's 128-byte header; a variable is a root dataset
// with the attribute MATLAB_class. MATLAB stores arrays column-major, so an m x n variable is an
// HDF5 dataset of dimensions (n, m) holding the same bytes. Written here:
//   double m x n      H5T_IEEE_F64LE, MATLAB_class "double"
//   char m x L        uint16 (UTF-16 code units), MATLAB_class "char", MATLAB_int_decode 2: a
//                     text per row, rows padded with blanks (MATLAB: cellstr(v), or strtrim)
//   empty (0 x 0 ...) uint64 [m n] holding the dimensions, MATLAB_empty 1, its MATLAB_class
// Only root variables of these kinds (no structs, no cells), which every MATLAB release since
// R2006b loads with `load`.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace ttfit::data {

class MatWriter {
 public:
  // Creates `file` (truncating it); `name` is the file named in messages (the final path when
  // `file` is a temporary one). Write failures throw std::runtime_error naming `name`.
  MatWriter(const std::string& file, std::string name);
  ~MatWriter();
  MatWriter(const MatWriter&) = delete;
  MatWriter& operator=(const MatWriter&) = delete;

  void Row(const std::string& var, const std::vector<double>& v);     // 1 x n
  void Column(const std::string& var, const std::vector<double>& v);  // n x 1
  void Scalar(const std::string& var, double v);                      // 1 x 1
  // rows x cols from column-major values (values.size() == rows * cols).
  void Matrix(const std::string& var, std::size_t rows, std::size_t cols, const std::vector<double>& column_major);
  void Text(const std::string& var, const std::string& utf8);                    // 1 x L char
  void TextRows(const std::string& var, const std::vector<std::string>& utf8);  // n x L char

  // Closes the HDF5 file and writes MATLAB's header into the user block.
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A variable read back: its MATLAB dimensions and class; numbers column-major (double
// variables), texts one per row with the padding blanks removed (char variables).
struct MatVariable {
  std::size_t rows = 0, cols = 0;
  std::string matlab_class;
  std::vector<double> numbers;
  std::vector<std::string> texts;
};

// Reads variable `var` of a MATLAB v7.3 file written by MatWriter (double, char, empty).
// DataError naming the file and variable when it is missing or of another kind.
MatVariable ReadMatVariable(const std::string& path, const std::string& var);
// The names of the file's root variables, sorted.
std::vector<std::string> MatVariableNames(const std::string& path);

}  // namespace ttfit::data
