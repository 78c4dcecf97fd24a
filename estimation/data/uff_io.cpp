// Universal File Format dataset 58 (function at nodal DOF), ASCII and binary (58b), as test
// systems export FRFs (docs/dataset_format.md "UFF58"). Each ttfit point is a group of 58
// records: its TTFRF (function type 4, response T_out over reference T_in; complex when the
// point has a phase), and where present its coherence (type 6), speed FRF (type 4, response
// S_out) and the tones' record numbers and excitation phases (type 0, response RECORD /
// TONEPHASE). A raw time record is a group of time responses (type 1, abscissa time, responses
// T_in, T_out and S_in, S_out where present) and its tones and excitation phases (type 0,
// responses TONES / TPHASES over the tone index). The operating point is written as key=value
// pairs in ID lines 4 and 5 (with the record's name and sampling rate on its time data) and the
// speed also as the z-axis value (z-axis type 19, rpm), which is where other writers put it.
#include "common/percent.hpp"
#include "estimation/data/dataset.hpp"
#include "estimation/data/io.hpp"
#include "estimation/data/validate.hpp"
#include "estimation/signal/frf.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace ttfit::data::detail {
namespace {

constexpr int kTimeResponse = 1, kFrf = 4, kTransmissibility = 5, kCoherence = 6, kGeneral = 0;
constexpr int kRealSingle = 2, kRealDouble = 4, kComplexSingle = 5, kComplexDouble = 6;
constexpr int kRpm = 19, kFrequency = 18, kTime = 17;

static_assert(std::endian::native == std::endian::little, "binary UFF58 is written and read as little-endian (byte ordering 1)");

// A finite number of a UFF field (FORTRAN 'D' exponents accepted; independent of the locale), or
// nullopt.
std::optional<double> FiniteNumber(std::string t) {
  std::replace(t.begin(), t.end(), 'D', 'E');
  std::replace(t.begin(), t.end(), 'd', 'e');
  const char* first = t.data() + (!t.empty() && t[0] == '+' ? 1 : 0);
  double v = 0;
  const auto r = std::from_chars(first, t.data() + t.size(), v, std::chars_format::general);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// ---- writing -------------------------------------------------------------------------------

// Percent-encoding of the characters a key=value ID line cannot hold as they are.
std::string Encode(const std::string& s) {
  std::string o;
  for (unsigned char c : s) {
    if (c == '%' || c == ' ' || c == '=' || c < 0x20 || c >= 0x7f) {
      o += fmt::format("%{:02X}", c);
    } else {
      o += static_cast<char>(c);
    }
  }
  return o;
}

std::string IdLine(const std::string& text, const std::string& name, const std::string& what) {
  if (text.size() > 80) {
    throw DataError(fmt::format("{}: {}: {} characters; a UFF58 ID line holds 80 (write .h5)", name, what, text.size()));
  }
  if (text.find_first_of("\r\n") != std::string::npos) {
    throw DataError(fmt::format("{}: {}: holds a line break; a UFF58 ID line cannot (write .h5)", name, what));
  }
  return text;
}

struct Function {
  int type = kFrf;
  std::string response = "T_out", reference = "T_in";
  int ordinate_type = 0;  // record 9's specific data type (19: rpm)
  std::string ordinate_label = "TTFRF", ordinate_unit = "Nm/Nm";
  std::vector<double> re, im;  // im empty: real
};

// Record 7's abscissa and record 8: even (start, increment) or uneven (every value written).
struct Abscissa {
  int type = kFrequency;
  std::string label = "Frequency", unit = "Hz";
  bool even = false;
  double x0 = 0, dx = 0;
  std::vector<double> x;  // uneven: the values
};

// "%13.5E" as FORTRAN writes E13.5 (a two-digit exponent at least; C gives the same).
std::string E(double v, int width, int digits) { return fmt::format("{:>{}.{}E}", v, width, digits); }

void AppendBinary(std::string& out, double v, bool single) {
  if (single) {
    const float f = static_cast<float>(v);
    char b[4];
    std::memcpy(b, &f, 4);
    out.append(b, 4);
  } else {
    char b[8];
    std::memcpy(b, &v, 8);
    out.append(b, 8);
  }
}

// A value as E13.5 writes it and reads it back.
double ThroughE13(double v) {
  std::string t = E(v, 13, 5);
  t.erase(0, t.find_first_not_of(' '));
  return FiniteNumber(t).value_or(std::nan(""));
}

// The abscissa of an FRF's tones: even spacing when the tones are, as record 7 writes its start
// and increment (E13.5) to 1e-12; else each tone's frequency: in binary as a double, in ASCII as
// E13.5 (6 digits), which must hold it.
Abscissa FrequencyAbscissa(const std::vector<double>& f, bool binary, const std::string& name) {
  Abscissa a;
  const double df = f.size() >= 2 ? ThroughE13((f.back() - f.front()) / static_cast<double>(f.size() - 1)) : 0;
  const double f0 = ThroughE13(f.front());
  a.even = f.size() >= 2 && df > 0;
  for (size_t i = 0; i < f.size() && a.even; ++i) {
    const double fi = f0 + df * static_cast<double>(i);
    a.even = binary ? f[i] == fi : std::abs(f[i] - fi) <= 1e-12 * f.back();  // binary: every frequency exact
  }
  if (!a.even && !binary) {
    for (double x : f) {
      if (std::abs(ThroughE13(x) - x) > 1e-12 * std::abs(x)) {
        throw DataError(fmt::format("{}: frequency {} Hz needs more than the 6 digits of UFF58 ASCII's abscissa (E13.5): write "
                                    "binary UFF58 (ttfit data convert --uff-binary) or .h5", name, Num(x)));
      }
    }
  }
  if (a.even) {
    a.x0 = f0;
    a.dx = df;
  } else {
    a.x = f;
  }
  return a;
}

// A time record's abscissa: t = k / fs from 0 (record 7 holds 1/fs to 6 digits; the exact rate
// is the ID lines' fs=).
Abscissa TimeAbscissa(double fs_Hz) {
  Abscissa a;
  a.type = kTime;
  a.label = "Time";
  a.unit = "s";
  a.even = true;
  a.dx = ThroughE13(1.0 / fs_Hz);
  return a;
}

// The tone index 1, 2, ... of a record's TONES / TPHASES.
Abscissa IndexAbscissa() {
  Abscissa a;
  a.type = 0;
  a.label = "Tone";
  a.unit = "NONE";
  a.even = true;
  a.x0 = 1;
  a.dx = 1;
  return a;
}

std::string Record58(const std::vector<std::string>& id, int function_id, const Function& fn, const Abscissa& ax, double z_rpm,
                     bool binary) {
  const bool complex = !fn.im.empty();
  const int ord = complex ? kComplexDouble : kRealDouble;
  const bool even = ax.even;
  const size_t n = fn.re.size();
  std::string head;
  for (const auto& line : id) head += fmt::format("{:<80}\n", line);
  head += fmt::format("{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}\n", fn.type, function_id, 1, 0, fn.response, 1, 0,
                      fn.reference, 1, 0);
  head += fmt::format("{:>10}{:>10}{:>10}{}{}{}\n", ord, n, even ? 1 : 0, E(even ? ax.x0 : 0.0, 13, 5), E(even ? ax.dx : 0.0, 13, 5),
                      E(z_rpm, 13, 5));
  const auto axis = [](int type, const std::string& label, const std::string& unit) {
    return fmt::format("{:>10}{:>5}{:>5}{:>5} {:<20} {:<20}\n", type, 0, 0, 0, label, unit);
  };
  head += axis(ax.type, ax.label, ax.unit);
  head += axis(fn.ordinate_type, fn.ordinate_label, fn.ordinate_unit);
  head += axis(0, "NONE", "NONE");
  head += axis(kRpm, "Speed", "rpm");
  // the values in record 12's order: even: y (re, im); uneven: x, y (re, im)
  std::vector<double> v;
  for (size_t i = 0; i < n; ++i) {
    if (!even) v.push_back(ax.x[i]);
    v.push_back(fn.re[i]);
    if (complex) v.push_back(fn.im[i]);
  }
  if (binary) {
    std::string data;
    for (double x : v) AppendBinary(data, x, false);
    return fmt::format("{:>6}\n{:>6}{:1}{:>6}{:>6}{:>12}{:>12}{:>6}{:>6}{:>12}{:>12}\n", -1, 58, "b", 1, 2, 11, data.size(), 0, 0, 0, 0) +
           head + data + fmt::format("\n{:>6}\n", -1);
  }
  std::string body;
  const size_t per_tone = (even ? 0 : 1) + (complex ? 2 : 1);
  if (even) {  // 4E20.12
    for (size_t i = 0; i < v.size(); ++i) body += E(v[i], 20, 12) + ((i % 4 == 3 || i + 1 == v.size()) ? "\n" : "");
  } else {  // uneven: x E13.5 then the ordinate(s) E20.12; complex one tone per line, real two
    const size_t tones_per_line = complex ? 1 : 2;
    for (size_t t = 0; t < n; ++t) {
      body += E(v[t * per_tone], 13, 5);
      for (size_t k = 1; k < per_tone; ++k) body += E(v[t * per_tone + k], 20, 12);
      if ((t + 1) % tones_per_line == 0 || t + 1 == n) body += "\n";
    }
  }
  return fmt::format("{:>6}\n{:>6}\n", -1, 58) + head + body + fmt::format("{:>6}\n", -1);
}

// ---- reading -------------------------------------------------------------------------------

struct Parsed {
  int dataset = 0;     // 1-based number of the dataset in the file
  int line = 0;        // 1-based line of its "58" header
  std::vector<std::string> id;
  int type = 0, function_id = 0;
  std::string response, reference;
  int ord = 0;
  bool even = false;
  double x0 = 0, dx = 0, z = 0;
  int x_type = 0, z_type = 0;
  int y_type = 0;      // record 9 field 1: the ordinate's data type (19: rpm)
  std::string y_unit;  // record 9: the ordinate's unit label
  std::vector<double> x, re, im;
};


std::string Trim(std::string s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

class Reader {
 public:
  Reader(std::string path, std::string text) : path_(std::move(path)), text_(std::move(text)) {}

  std::vector<Parsed> ReadAll() {
    std::vector<Parsed> out;
    int dataset = 0;
    while (true) {
      // the next "-1" delimiter line opens a dataset
      std::string line;
      bool found = false;
      while (NextLine(line)) {
        if (Trim(line) == "-1") {
          found = true;
          break;
        }
        if (!Trim(line).empty()) Fail(line_, "text outside a dataset (expected the delimiter line '    -1')");
      }
      if (!found) break;
      std::string header;
      if (!NextLine(header)) Fail(line_, "the file ends after a delimiter line");
      ++dataset;
      const int header_line = line_;
      std::istringstream hs(header);
      std::string kind;
      hs >> kind;
      if (kind == "-1") Fail(line_, "an empty dataset (two delimiter lines in a row)");
      if (kind == "58" || kind == "58b") {
        out.push_back(Read58(dataset, header_line, kind == "58b", header));
      } else {
        SkipDataset();  // another dataset type (units 164, header 151, ...): not ours
      }
    }
    return out;
  }

 private:
  [[noreturn]] void Fail(int line, const std::string& what) const {
    throw DataError(fmt::format("{}: line {}: {}", path_, line, what));
  }
  [[noreturn]] void FailIn(const Parsed& p, int line, const std::string& what) const {
    throw DataError(fmt::format("{}: dataset {} (58 at line {}): line {}: {}", path_, p.dataset, p.line, line, what));
  }
  bool NextLine(std::string& line) {
    if (pos_ >= text_.size()) return false;
    const size_t e = text_.find('\n', pos_);
    line = text_.substr(pos_, e == std::string::npos ? std::string::npos : e - pos_);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos_ = e == std::string::npos ? text_.size() : e + 1;
    ++line_;
    return true;
  }
  // The dataset's closing delimiter: only blank lines (or `extra`'s complaint) before it, and a
  // file that ends without it is truncated.
  void ExpectClosing(const Parsed& p, const std::string& extra = "text after the data (expected the closing '    -1')") {
    std::string line;
    while (NextLine(line)) {
      if (Trim(line) == "-1") return;
      if (!Trim(line).empty()) FailIn(p, line_, extra);
    }
    FailIn(p, line_, "the file ends without the dataset's closing '    -1' (truncated?)");
  }
  void SkipDataset() {
    std::string line;
    while (NextLine(line)) {
      if (Trim(line) == "-1") return;
    }
    Fail(line_, "the file ends inside a dataset (no closing '    -1')");
  }
  // A fixed-width field of a record line (1-based first column, width); blank = 0 / "".
  static std::string Field(const std::string& line, size_t first, size_t width) {
    if (line.size() < first) return "";
    return line.substr(first - 1, width);
  }
  int Int(const Parsed& p, const std::string& line, size_t first, size_t width, const char* what) const {
    const std::string t = Trim(Field(line, first, width));
    if (t.empty()) return 0;
    try {
      size_t used = 0;
      const long v = std::stol(t, &used);
      if (used != t.size() || v < INT32_MIN || v > INT32_MAX) throw std::invalid_argument(t);
      return static_cast<int>(v);
    } catch (const std::exception&) {
      FailIn(p, line_, fmt::format("{} (columns {}-{}): '{}' is not a whole number", what, first, first + width - 1, t));
    }
  }
  double Real(const Parsed& p, const std::string& text, int line, const std::string& what) const {
    const std::string t = Trim(text);
    const auto v = FiniteNumber(t);
    if (!v) FailIn(p, line, fmt::format("{}: '{}' is not a finite number", what, t));
    return *v;
  }

  Parsed Read58(int dataset, int header_line, bool binary, const std::string& header) {
    Parsed p;
    p.dataset = dataset;
    p.line = header_line;
    size_t nbytes = 0;
    if (binary) {
      // Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12): 58 b, byte order, float format, ASCII lines, bytes
      const int order = Int(p, header, 8, 6, "58b header: byte ordering");
      const int floats = Int(p, header, 14, 6, "58b header: floating-point format");
      const int lines = Int(p, header, 20, 12, "58b header: ASCII lines");
      const long bytes = Int(p, header, 32, 12, "58b header: bytes that follow");
      if (order != 1) FailIn(p, header_line, fmt::format("58b header: byte ordering {} (only 1, little-endian, is read)", order));
      if (floats != 2) FailIn(p, header_line, fmt::format("58b header: floating-point format {} (only 2, IEEE 754, is read)", floats));
      if (lines != 11) FailIn(p, header_line, fmt::format("58b header: {} ASCII lines follow (dataset 58 has 11)", lines));
      if (bytes <= 0) FailIn(p, header_line, "58b header: the number of bytes that follow must be > 0");
      nbytes = static_cast<size_t>(bytes);
    }
    std::string r[12];
    for (int k = 1; k <= 11; ++k) {
      if (!NextLine(r[k])) FailIn(p, line_, fmt::format("the file ends in record {}", k));
      if (Trim(r[k]) == "-1") FailIn(p, line_, fmt::format("the dataset ends at record {} (58 has 11 header records)", k));
    }
    for (int k = 1; k <= 5; ++k) p.id.push_back(Trim(r[k]));
    const int l6 = line_ - 5, l7 = line_ - 4, l8 = line_ - 3, l11 = line_;
    // record 6: Format(2(I5,I10),2(1X,10A1,I10,I4))
    line_ = l6;
    p.type = Int(p, r[6], 1, 5, "record 6 field 1 (function type)");
    p.function_id = Int(p, r[6], 6, 10, "record 6 field 2 (function id)");
    p.response = Trim(Field(r[6], 32, 10));
    p.reference = Trim(Field(r[6], 57, 10));
    // record 7: Format(3I10,3E13.5)
    line_ = l7;
    p.ord = Int(p, r[7], 1, 10, "record 7 field 1 (ordinate data type)");
    const int n = Int(p, r[7], 11, 10, "record 7 field 2 (number of values)");
    const int spacing = Int(p, r[7], 21, 10, "record 7 field 3 (abscissa spacing)");
    if (p.ord != kRealSingle && p.ord != kRealDouble && p.ord != kComplexSingle && p.ord != kComplexDouble) {
      FailIn(p, l7, fmt::format("record 7 field 1: ordinate data type {} (2, 4, 5 or 6: real or complex, single or double)", p.ord));
    }
    if (n <= 0) FailIn(p, l7, fmt::format("record 7 field 2: {} values (must be > 0)", n));
    if (spacing != 0 && spacing != 1) FailIn(p, l7, fmt::format("record 7 field 3: abscissa spacing {} (0 uneven, 1 even)", spacing));
    p.even = spacing == 1;
    const auto blank_or = [&](size_t first, const char* what) {  // FORTRAN reads a blank field as 0
      const std::string t = Field(r[7], first, 13);
      return Trim(t).empty() ? 0.0 : Real(p, t, l7, what);
    };
    p.x0 = blank_or(31, "record 7 field 4 (abscissa minimum)");
    p.dx = blank_or(44, "record 7 field 5 (abscissa increment)");
    const std::string zf = Field(r[7], 57, 13);
    p.z = Trim(zf).empty() ? 0 : Real(p, zf, l7, "record 7 field 6 (z-axis value)");
    line_ = l8;
    p.x_type = Int(p, r[8], 1, 10, "record 8 field 1 (abscissa data type)");
    line_ = l8 + 1;
    p.y_type = Int(p, r[9], 1, 10, "record 9 field 1 (ordinate data type)");
    p.y_unit = Trim(Field(r[9], 48, 20));
    line_ = l11;
    p.z_type = Int(p, r[11], 1, 10, "record 11 field 1 (z-axis data type)");
    if (p.even && !(p.dx > 0)) FailIn(p, l7, fmt::format("record 7 field 5: abscissa increment {} must be > 0 (even spacing)", p.dx));

    const bool complex = p.ord == kComplexSingle || p.ord == kComplexDouble;
    const bool single = p.ord == kRealSingle || p.ord == kComplexSingle;
    const size_t per = (p.even ? 0 : 1) + (complex ? 2 : 1);
    const size_t count = static_cast<size_t>(n) * per;
    std::vector<double> v;  // no reserve: `count` is the file's claim, checked against its bytes below
    if (binary) {
      const size_t width = single ? 4 : 8;
      if (nbytes != count * width) {
        FailIn(p, p.line, fmt::format("58b header: {} bytes follow, but {} values of {} bytes need {}", nbytes, count, width, count * width));
      }
      if (pos_ + nbytes > text_.size()) FailIn(p, line_, fmt::format("the file ends inside the {} bytes of binary data", nbytes));
      for (size_t i = 0; i < count; ++i) {
        const char* b = text_.data() + pos_ + i * width;
        double x = 0;
        if (single) {
          float f = 0;
          std::memcpy(&f, b, 4);
          x = f;
        } else {
          std::memcpy(&x, b, 8);
        }
        if (!std::isfinite(x)) FailIn(p, line_, fmt::format("binary value {} is not finite", i + 1));
        v.push_back(x);
      }
      for (size_t i = 0; i < nbytes; ++i) line_ += text_[pos_ + i] == '\n' ? 1 : 0;
      pos_ += nbytes;
      ExpectClosing(p);
    } else {
      // record 12, fixed width: double data have the abscissa in E13.5 and the ordinates in
      // E20.12 (4 per line, even); single data 6E13.5
      std::string line;
      while (v.size() < count) {
        if (!NextLine(line)) FailIn(p, line_, fmt::format("the file ends after {} of {} data values", v.size(), count));
        if (Trim(line) == "-1") FailIn(p, line_, fmt::format("the dataset ends after {} of {} data values", v.size(), count));
        size_t col = 0;
        while (col < line.size() && v.size() < count) {
          const size_t k = v.size() % per;  // position within a tone: abscissa first when uneven
          const size_t width = single || (!p.even && k == 0) ? 13 : 20;
          const std::string cell = line.substr(col, width);
          col += width;
          if (Trim(cell).empty()) {
            if (col < line.size()) FailIn(p, line_, fmt::format("data value {}: a blank field inside the line", v.size() + 1));
            break;  // the line's end
          }
          v.push_back(Real(p, cell, line_, fmt::format("data value {}", v.size() + 1)));
        }
      }
      ExpectClosing(p, fmt::format("more data than the {} values record 7 gives", n));
    }
    for (int i = 0; i < n; ++i) {
      const size_t b = static_cast<size_t>(i) * per;
      p.x.push_back(p.even ? p.x0 + p.dx * i : v[b]);
      p.re.push_back(v[b + (p.even ? 0 : 1)]);
      if (complex) p.im.push_back(v[b + (p.even ? 1 : 2)]);
    }
    return p;
  }

  std::string path_, text_;
  size_t pos_ = 0;
  int line_ = 0;
};

// key=value pairs of an ID line ("point=750rpm rpm=750 ..."), decoded.
std::map<std::string, std::string> Keys(const std::string& line) {
  std::map<std::string, std::string> m;
  std::istringstream is(line);
  std::string w;
  while (is >> w) {
    const auto eq = w.find('=');
    if (eq != std::string::npos && eq > 0) m[w.substr(0, eq)] = PercentDecode(w.substr(eq + 1));
  }
  return m;
}

double KeyNumber(const std::string& path, const Parsed& p, const std::map<std::string, std::string>& keys, const std::string& key) {
  const std::string& t = keys.at(key);
  const auto v = FiniteNumber(t);
  if (!v) {
    throw DataError(fmt::format("{}: dataset {} (58 at line {}): ID lines 4-5: {}='{}' is not a finite number", path, p.dataset,
                                p.line, key, t));
  }
  return *v;
}

// The tones of a time record whose file does not list them: the lines of T_in's spectrum over the
// whole record (mean removed, no window) of at least 0.3 of the largest. A multi-sine whose tones
// lie on the record's frequency grid (a whole number of periods in the record, as the lab's tones
// do) is a set of single lines there, adjacent tones included, so this gives exactly its tones (a
// tone off the grid would show as its two neighbouring lines; processing refuses those later).
std::vector<double> DetectTones(const std::vector<double>& t_in, double fs_Hz, const std::string& at) {
  double mean = 0;
  for (double v : t_in) mean += v / static_cast<double>(t_in.size());
  std::vector<double> x(t_in.size());
  for (size_t i = 0; i < x.size(); ++i) x[i] = t_in[i] - mean;
  if (x.size() < 8) throw DataError(fmt::format("{}: {} samples of T_in: too short to find its tones", at, x.size()));
  const auto spec = signal::LinearSpectrum(x, signal::Window::Uniform);
  double top = 0;
  for (size_t k = 1; k + 1 < spec.size(); ++k) top = std::max(top, std::abs(spec[k]));
  std::vector<double> tones;
  for (size_t k = 1; k + 1 < spec.size() && top > 0; ++k) {
    const double a = std::abs(spec[k]);
    if (a >= 0.3 * top) {
      tones.push_back(static_cast<double>(k) * fs_Hz / static_cast<double>(x.size()));
    }
  }
  if (tones.empty()) throw DataError(fmt::format("{}: T_in holds no tone (constant)", at));
  return tones;
}

std::string UpperCase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

bool Upper(const std::string& a, const char* b) { return UpperCase(a) == b; }

}  // namespace

void WriteUff(const Dataset& dataset, const std::string& file, const std::string& name, bool binary) {
  std::string out;
  int function_id = 0;
  for (const auto& pt : dataset.points) {
    // ID line 3: "x=<excitation>|p=<processing>", the texts as they are ('|' cannot be held)
    std::string l3;
    for (const auto& [key, text] : {std::pair{"x", pt.excitation}, std::pair{"p", pt.processing}}) {
      if (!text) continue;
      if (text->find('|') != std::string::npos) {
        throw DataError(fmt::format("{}: point {}: {} holds '|', which UFF58's ID line 3 cannot (write .h5)", name, pt.id,
                                    key[0] == 'x' ? "excitation" : "processing"));
      }
      l3 += (l3.empty() ? "" : "|") + std::string(key) + "=" + *text;
    }
    // ID lines 4-5: "ttfit" and the operating point as key=value pairs (and a record's name and
    // sampling rate), wrapped at 80 characters
    const auto id_lines = [&](const std::vector<std::string>& extra, const std::string& what) {
      std::vector<std::string> tokens = {"ttfit", "id=" + Encode(pt.id), "rpm=" + Num(pt.output_speed_rpm),
                                         "Tm=" + Num(pt.mean_torque_Nm), "Td=" + Num(pt.dynamic_torque_Nm), "cl=" + pt.clutch};
      if (pt.input_speed_rpm) tokens.push_back("rin=" + Num(*pt.input_speed_rpm));
      if (pt.speed_ratio) tokens.push_back("SR=" + Num(*pt.speed_ratio));
      if (pt.label) tokens.push_back("lb=" + Encode(*pt.label));
      tokens.insert(tokens.end(), extra.begin(), extra.end());
      std::vector<std::string> lines(1);
      for (const auto& t : tokens) {
        const std::string joined = lines.back().empty() ? t : lines.back() + " " + t;
        if (joined.size() <= 80) {
          lines.back() = joined;
        } else {
          lines.push_back(t);
        }
        if (lines.size() > 2 || t.size() > 80) {
          throw DataError(fmt::format("{}: point {}: {} needs more than UFF58's ID lines 4-5 (160 characters) hold (write .h5)",
                                      name, pt.id, what));
        }
      }
      lines.resize(2);
      return std::vector<std::string>{IdLine(dataset.hardware, name, "hardware (ID line 1)"),
                                      IdLine(dataset.description, name, "description (ID line 2)"),
                                      IdLine(l3, name, fmt::format("point {}: excitation and processing (ID line 3)", pt.id)),
                                      lines[0], lines[1]};
    };
    const auto function = [](int type, const char* response, const char* reference, int ordinate_type, const char* label,
                             const char* unit, const std::vector<double>& v) {
      Function f;
      f.type = type;
      f.response = response;
      f.reference = reference;
      f.ordinate_type = ordinate_type;
      f.ordinate_label = label;
      f.ordinate_unit = unit;
      f.re = v;
      return f;
    };
    if (!pt.ttfrf.empty()) {  // a point of raw records only has no FRF yet
      const auto id = id_lines({}, "its operating point");
      const Abscissa freq = FrequencyAbscissa(pt.frequency_Hz, binary, name);
      Function h;
      h.re = pt.ttfrf;
      if (!pt.phase_deg.empty()) {
        h.re.clear();
        for (size_t i = 0; i < pt.ttfrf.size(); ++i) {
          const double a = pt.phase_deg[i] * 3.14159265358979323846 / 180.0;
          h.re.push_back(pt.ttfrf[i] * std::cos(a));
          h.im.push_back(pt.ttfrf[i] * std::sin(a));
        }
      }
      out += Record58(id, ++function_id, h, freq, pt.output_speed_rpm, binary);
      const auto extra = [&](int type, const char* response, const char* label, const char* unit, const std::vector<double>& v) {
        out += Record58(id, ++function_id, function(type, response, "T_in", 0, label, unit, v), freq, pt.output_speed_rpm, binary);
      };
      if (!pt.coherence.empty()) extra(kCoherence, "T_out", "Coherence", "NONE", pt.coherence);
      if (!pt.speed_frf.empty()) extra(kFrf, "S_out", "Speed FRF", "rpm/Nm", pt.speed_frf);
      if (!pt.record.empty()) extra(kGeneral, "RECORD", "Record", "NONE", std::vector<double>(pt.record.begin(), pt.record.end()));
      if (!pt.tone_phase_deg.empty()) extra(kGeneral, "TONEPHASE", "Tone phase", "deg", pt.tone_phase_deg);
    }
    for (const RawRecord& rec : pt.records) {
      const auto id = id_lines({"rec=" + Encode(rec.name), "fs=" + Num(rec.fs_Hz)}, fmt::format("record {}'s operating point", rec.name));
      const Abscissa time = TimeAbscissa(rec.fs_Hz);
      const auto channel = [&](const char* response, int type, const char* label, const char* unit, const std::vector<double>& v) {
        out += Record58(id, ++function_id, function(kTimeResponse, response, "NONE", type, label, unit, v), time, pt.output_speed_rpm,
                        binary);
      };
      channel("T_in", 0, "Torque", "Nm", rec.t_in_Nm);
      channel("T_out", 0, "Torque", "Nm", rec.t_out_Nm);
      if (!rec.s_in_rpm.empty()) {
        channel("S_in", kRpm, "Speed", "rpm", rec.s_in_rpm);
        channel("S_out", kRpm, "Speed", "rpm", rec.s_out_rpm);
      }
      out += Record58(id, ++function_id, function(kGeneral, "TONES", "NONE", kFrequency, "Tone", "Hz", rec.tones_Hz), IndexAbscissa(),
                      pt.output_speed_rpm, binary);
      if (!rec.phases_deg.empty()) {
        out += Record58(id, ++function_id, function(kGeneral, "TPHASES", "NONE", 0, "Tone phase", "deg", rec.phases_deg),
                        IndexAbscissa(), pt.output_speed_rpm, binary);
      }
    }
  }
  std::ofstream f(file, std::ios::binary);
  if (!f || !(f << out) || !f.flush()) throw std::runtime_error(fmt::format("{}: cannot write {}", name, file));
}

Dataset ReadUff(const std::string& path) {
  RequireInputFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  Reader reader(path, ss.str());
  const std::vector<Parsed> all = reader.ReadAll();
  if (all.empty()) throw DataError(fmt::format("{}: no dataset 58 in the file (a UFF58 file of FRFs)", path));
  Dataset ds;
  ds.hardware = all.front().id[0];
  ds.description = all.front().id[1];
  std::map<std::string, size_t> index;  // point id -> ds.points
  std::map<std::string, std::pair<int, int>> first_dataset;  // point id -> (dataset, line) of its first 58
  std::map<std::string, std::map<std::string, int>> seen;  // point id -> field -> dataset that gave it
  const auto where = [&](const Parsed& p) { return fmt::format("{}: dataset {} (58 at line {})", path, p.dataset, p.line); };
  // raw time records, per point in the order they appear
  struct RecordBuild {
    RawRecord rec;
    int dataset = 0, line = 0;         // its first 58
    std::map<std::string, int> seen;   // channel -> dataset
    bool tones_given = false;
    std::optional<double> fs_Hz;       // of its first channel
  };
  std::map<std::string, std::vector<RecordBuild>> records;
  for (const Parsed& p : all) {
    // a time response over time (or an abscissa of unknown kind): a raw record's channel; any other
    // function over time (auto- and cross-correlations, ...) and a time response over frequency are not
    const bool time = p.type == kTimeResponse && (p.x_type == kTime || p.x_type == 0);
    if (!time && (p.type == kTimeResponse || p.x_type == kTime)) {
      throw DataError(fmt::format("{}: function type {} over abscissa data type {}: time records are read as function type 1 "
                                  "(time response) over time (17)",
                                  where(p), p.type, p.x_type));
    }
    const bool tone_list = p.type == kGeneral && (Upper(p.response, "TONES") || Upper(p.response, "TPHASES"));
    if (!time && !tone_list && p.x_type != kFrequency && p.x_type != 0) {
      throw DataError(fmt::format("{}: record 8 field 1: abscissa data type {} (18, frequency, or 0 expected)", where(p), p.x_type));
    }
    // ttfit's keys (ID lines 4-5 starting "ttfit"), else the speed from the z axis
    const bool ours = p.id[3].rfind("ttfit ", 0) == 0;
    const auto keys = ours ? Keys(p.id[3] + " " + p.id[4]) : std::map<std::string, std::string>{};
    std::optional<double> rpm;
    if (keys.count("rpm")) rpm = KeyNumber(path, p, keys, "rpm");
    else if (p.z_type == kRpm) rpm = p.z;
    if (!rpm) {
      throw DataError(fmt::format("{}: no speed: give it as the z-axis value with record 11's data type 19 (rpm), or as rpm=... "
                                  "in ID line 4 after 'ttfit'", where(p)));
    }
    const std::string id = keys.count("id") ? keys.at("id") : fmt::format("{}rpm", Num(*rpm));
    if (!index.count(id)) {
      MeasuredPoint mp;
      mp.id = id;
      mp.output_speed_rpm = *rpm;
      if (keys.count("Tm")) mp.mean_torque_Nm = KeyNumber(path, p, keys, "Tm");
      if (keys.count("Td")) mp.dynamic_torque_Nm = KeyNumber(path, p, keys, "Td");
      if (keys.count("cl")) mp.clutch = keys.at("cl");
      if (keys.count("rin")) mp.input_speed_rpm = KeyNumber(path, p, keys, "rin");
      if (keys.count("SR")) mp.speed_ratio = KeyNumber(path, p, keys, "SR");
      if (keys.count("lb")) mp.label = keys.at("lb");
      if (ours) {  // ID line 3: x=<excitation>|p=<processing>
        std::istringstream l3(p.id[2]);
        std::string part;
        while (std::getline(l3, part, '|')) {
          if (part.rfind("x=", 0) == 0) mp.excitation = part.substr(2);
          if (part.rfind("p=", 0) == 0) mp.processing = part.substr(2);
        }
      }
      index[id] = ds.points.size();
      first_dataset[id] = {p.dataset, p.line};
      ds.points.push_back(std::move(mp));
    }
    MeasuredPoint& mp = ds.points[index[id]];
    if (time || tone_list) {
      auto& list = records[id];
      const std::string channel = UpperCase(p.response);
      if (time && channel != "T_IN" && channel != "T_OUT" && channel != "S_IN" && channel != "S_OUT") {
        throw DataError(fmt::format("{}: record 6 field 5: response '{}': the channels of a time record are T_in, T_out, S_in and S_out",
                                    where(p), p.response));
      }
      // the record: ttfit's rec=<name>; else the point's last one, or a new one when this channel is in it already
      RecordBuild* rb = nullptr;
      if (keys.count("rec")) {
        for (auto& r : list) rb = r.rec.name == keys.at("rec") ? &r : rb;
      } else if (!list.empty() && !list.back().seen.count(channel)) {
        rb = &list.back();
      }
      if (!rb) {
        if (!time) {
          throw DataError(keys.count("rec")
                              ? fmt::format("{}: {} of record {}, whose time data (T_in, T_out) do not come before it", where(p),
                                            p.response, keys.at("rec"))
                              : fmt::format("{}: {} before any time data of point {} (its record's T_in, T_out first)", where(p),
                                            p.response, id));
        }
        list.emplace_back();
        rb = &list.back();
        rb->rec.name = keys.count("rec") ? keys.at("rec") : std::to_string(list.size());
        rb->dataset = p.dataset;
        rb->line = p.line;
      }
      auto [it, fresh] = rb->seen.emplace(channel, p.dataset);
      if (!fresh) {
        throw DataError(fmt::format("{}: a second {} for point {} record {} (the first is dataset {})", where(p), p.response, id,
                                    rb->rec.name, it->second));
      }
      if (!p.im.empty()) throw DataError(fmt::format("{}: record 7 field 1: {} is real; ordinate data type {} is complex", where(p), p.response, p.ord));
      if (tone_list) {
        (channel == "TONES" ? rb->rec.tones_Hz : rb->rec.phases_deg) = p.re;
        rb->tones_given = rb->tones_given || channel == "TONES";
        continue;
      }
      if (!p.even) throw DataError(fmt::format("{}: record 7 field 3: a time record must be evenly sampled (spacing 1)", where(p)));
      if ((channel == "S_IN" || channel == "S_OUT") && p.y_type != kRpm && !Upper(p.y_unit, "RPM")) {
        throw DataError(fmt::format("{}: record 9: {} has the ordinate data type {} and unit '{}': speeds are read in rpm (data type "
                                    "19, or the unit rpm)",
                                    where(p), p.response, p.y_type, p.y_unit));
      }
      // the sampling rate: ttfit's fs= exactly (it must agree with the increment to its 6 digits);
      // else 1/increment, which record 7 holds to 6 digits, taken as the whole number of Hz within
      // that precision
      double fs = 1.0 / p.dx;
      if (!std::isfinite(fs) || !(fs > 0)) {
        throw DataError(fmt::format("{}: record 7 field 5: the increment {} s gives no sampling rate", where(p), Num(p.dx)));
      }
      if (keys.count("fs")) {
        const double given = KeyNumber(path, p, keys, "fs");
        if (!(given > 0) || std::abs(given * p.dx - 1) > 1e-5) {
          throw DataError(fmt::format("{}: ID lines 4-5: fs={} Hz disagrees with record 7's increment {} s (1/increment = {} Hz)",
                                      where(p), Num(given), Num(p.dx), Num(fs)));
        }
        fs = given;
      } else if (std::abs(fs - std::round(fs)) <= 1e-5 * fs) {
        fs = std::round(fs);
      }
      if (!rb->fs_Hz) rb->fs_Hz = rb->rec.fs_Hz = fs;
      if (std::abs(fs - *rb->fs_Hz) > 1e-9 * fs) {
        throw DataError(fmt::format("{}: sampled at {} Hz, the other channels of point {} record {} at {} Hz", where(p), Num(fs), id,
                                    rb->rec.name, Num(*rb->fs_Hz)));
      }
      (channel == "T_IN" ? rb->rec.t_in_Nm : channel == "T_OUT" ? rb->rec.t_out_Nm : channel == "S_IN" ? rb->rec.s_in_rpm
                                                                                        : rb->rec.s_out_rpm) = p.re;
      continue;
    }
    std::string field;
    if (p.type == kFrf || p.type == kTransmissibility) field = Upper(p.response, "S_OUT") ? "speed_frf" : "ttfrf";
    else if (p.type == kCoherence) field = "coherence";
    else if (p.type == kGeneral && Upper(p.response, "RECORD")) field = "record";
    else if (p.type == kGeneral && Upper(p.response, "TONEPHASE")) field = "tone_phase_deg";
    else {
      throw DataError(fmt::format("{}: record 6 field 1: function type {} (4 FRF, 5 transmissibility, 6 coherence are read)", where(p),
                                  p.type));
    }
    auto [it, fresh] = seen[id].emplace(field, p.dataset);
    if (!fresh) throw DataError(fmt::format("{}: a second {} for point {} (the first is dataset {})", where(p), field, id, it->second));
    if (field != "ttfrf" && !p.im.empty()) {
      throw DataError(fmt::format("{}: record 7 field 1: {} is real; ordinate data type {} is complex", where(p), field, p.ord));
    }
    if (!p.x.empty() && !(p.x.front() > 0)) {
      throw DataError(fmt::format("{}: the first abscissa value is {} Hz: ttfit's TTFRFs lie above 0 Hz (drop the DC bin "
                                  "before the export)", where(p), Num(p.x.front())));
    }
    if (mp.frequency_Hz.empty()) {
      mp.frequency_Hz = p.x;
    } else {
      bool same = mp.frequency_Hz.size() == p.x.size();
      for (size_t i = 0; same && i < p.x.size(); ++i) same = std::abs(p.x[i] - mp.frequency_Hz[i]) <= 1e-9 * std::abs(p.x[i]);
      if (!same) throw DataError(fmt::format("{}: the abscissa of point {}'s {} differs from its other functions'", where(p), id, field));
    }
    if (field == "ttfrf") {
      for (size_t i = 0; i < p.re.size(); ++i) {
        const double im = p.im.empty() ? 0.0 : p.im[i];
        mp.ttfrf.push_back(std::hypot(p.re[i], im));
        if (!p.im.empty()) mp.phase_deg.push_back(std::atan2(im, p.re[i]) * 180.0 / 3.14159265358979323846);
      }
    } else if (field == "coherence") {
      mp.coherence = p.re;
    } else if (field == "speed_frf") {
      for (double v : p.re) mp.speed_frf.push_back(std::abs(v));
    } else if (field == "record") {
      for (double v : p.re) mp.record.push_back(RecordNumber(path, where(p), v));
    } else {
      mp.tone_phase_deg = p.re;
    }
  }
  for (auto& mp : ds.points) {
    for (auto& rb : records[mp.id]) {
      const std::string at = fmt::format("{}: point {} record {} (from dataset {}, 58 at line {})", path, mp.id, rb.rec.name, rb.dataset,
                                         rb.line);
      if (rb.rec.t_in_Nm.empty() || rb.rec.t_out_Nm.empty()) {
        throw DataError(fmt::format("{}: no {} (a time response with response T_in and one with T_out)", at,
                                    rb.rec.t_in_Nm.empty() ? "T_in" : "T_out"));
      }
      if (!rb.tones_given) rb.rec.tones_Hz = DetectTones(rb.rec.t_in_Nm, rb.rec.fs_Hz, at);
      mp.records.push_back(std::move(rb.rec));
    }
    if (mp.ttfrf.empty() && mp.records.empty()) {
      throw DataError(fmt::format("{}: point {} has no FRF (function type 4 or 5) and no time record (type 1)", path, mp.id));
    }
  }
  try {
    Validate(ds, path, Locator{});
  } catch (const DataError& e) {  // name the UFF dataset the point (or its record) came from
    std::string msg = e.what();
    for (const auto& [id, list] : records) {
      for (const auto& rb : list) {
        const std::string at = "/points/" + id + "/records/" + rb.rec.name;
        if (msg.find(at + "/") != std::string::npos || msg.find(at + ":") != std::string::npos || msg.find(at + " ") != std::string::npos) {
          throw DataError(msg + fmt::format(" (point {} record {} from dataset {}, 58 at line {})", id, rb.rec.name, rb.dataset, rb.line));
        }
      }
    }
    for (const auto& [id, at] : first_dataset) {
      if (msg.find("/points/" + id + "/") != std::string::npos || msg.find("/points/" + id + " ") != std::string::npos) {
        msg += fmt::format(" (point {} from dataset {}, 58 at line {})", id, at.first, at.second);
        break;
      }
    }
    throw DataError(msg);
  }
  return ds;
}

}  // namespace ttfit::data::detail
