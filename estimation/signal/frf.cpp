// Averaged spectra and tone responses of records (see frf.hpp for the conventions).
#include "estimation/signal/frf.hpp"

#include <Eigen/Core>
#include <unsupported/Eigen/FFT>
#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <tuple>

namespace ttfit::signal {
namespace {

using cd = std::complex<double>;

// Window samples, amplitude correction and the twiddle table cos/sin(2 pi m/N), m = 0..N-1, of
// one block length. Built once per (window, symmetry, N) and shared (thread-safe cache).
struct BlockTables {
  std::vector<double> w;
  double acf = 1;
  std::vector<double> cos_table, sin_table;
};

std::shared_ptr<const BlockTables> GetTables(Window window, WindowSymmetry symmetry, std::size_t n) {
  static std::mutex mutex;
  static std::map<std::tuple<int, int, std::size_t>, std::shared_ptr<const BlockTables>> cache;
  const auto key = std::make_tuple(static_cast<int>(window), static_cast<int>(symmetry), n);
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  auto t = std::make_shared<BlockTables>();
  t->w = MakeWindow(window, n, symmetry);
  t->acf = AmplitudeCorrection(t->w);
  t->cos_table.resize(n);
  t->sin_table.resize(n);
  for (std::size_t m = 0; m < n; ++m) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(m) / static_cast<double>(n);
    t->cos_table[m] = std::cos(a);
    t->sin_table[m] = std::sin(a);
  }
  std::lock_guard<std::mutex> lock(mutex);
  auto [it, inserted] = cache.emplace(key, std::move(t));
  return it->second;
}

void CheckSettings(double fs_Hz, const SpectralSettings& s) {
  if (!(fs_Hz > 0) || !std::isfinite(fs_Hz))
    throw std::invalid_argument(fmt::format("sampling rate fs = {} Hz must be > 0", fs_Hz));
  if (!(s.df_Hz > 0) || !std::isfinite(s.df_Hz))
    throw std::invalid_argument(fmt::format("spectral resolution df = {} Hz must be > 0", s.df_Hz));
  if (!(s.overlap >= 0 && s.overlap < 1))
    throw std::invalid_argument(fmt::format("overlap = {} must be in [0, 1)", s.overlap));
  if (!(s.tone_tolerance_Hz >= 0))
    throw std::invalid_argument(
        fmt::format("tone tolerance = {} Hz must be >= 0", s.tone_tolerance_Hz));
}

void CheckEqualLengths(std::size_t nx, std::size_t ny, const char* x_name, const char* y_name) {
  if (nx != ny)
    throw std::invalid_argument(fmt::format("signals {} and {} have unequal lengths ({} vs {} samples)",
                                            x_name, y_name, nx, ny));
}

// Linear spectrum value of each block at each tone: spectra[tone][block].
using ToneSpectra = std::vector<std::vector<cd>>;

struct ToneKernels {
  Segmentation seg;
  std::vector<std::size_t> bins;
  std::vector<Eigen::VectorXd> re, im;  // w[n] cos(2 pi k n/N), -w[n] sin(2 pi k n/N)
  double scale = 0;                     // 2 acf / N (tones are never at bin 0)
};

ToneKernels MakeKernels(std::size_t n_samples, double fs_Hz, std::span<const double> tones_Hz,
                        const SpectralSettings& s) {
  ToneKernels k;
  k.seg = ComputeSegmentation(n_samples, fs_Hz, s);
  const std::size_t n = k.seg.block_length;
  for (double f : tones_Hz) k.bins.push_back(ToneBin(f, fs_Hz, k.seg, s));
  const auto tables = GetTables(s.window, s.symmetry, n);
  k.scale = 2.0 * tables->acf / static_cast<double>(n);
  for (std::size_t bin : k.bins) {
    Eigen::VectorXd re(n), im(n);
    std::size_t m = 0;  // (bin * i) mod N, exact
    for (std::size_t i = 0; i < n; ++i) {
      re[i] = tables->w[i] * tables->cos_table[m];
      im[i] = -tables->w[i] * tables->sin_table[m];
      m += bin;
      if (m >= n) m -= n;
    }
    k.re.push_back(std::move(re));
    k.im.push_back(std::move(im));
  }
  return k;
}

ToneSpectra SpectraAtTones(std::span<const double> x, const ToneKernels& k) {
  const std::size_t n = k.seg.block_length;
  ToneSpectra out(k.bins.size(), std::vector<cd>(k.seg.n_blocks));
  for (std::size_t b = 0; b < k.seg.n_blocks; ++b) {
    const Eigen::Map<const Eigen::VectorXd> block(x.data() + b * k.seg.hop,
                                                  static_cast<Eigen::Index>(n));
    for (std::size_t t = 0; t < k.bins.size(); ++t)
      out[t][b] = k.scale * cd(block.dot(k.re[t]), block.dot(k.im[t]));
  }
  return out;
}

std::vector<ToneResponse> Combine(const ToneSpectra& xs, const ToneSpectra& ys,
                                  std::span<const double> tones_Hz, const char* x_name,
                                  const char* y_name) {
  std::vector<ToneResponse> out(tones_Hz.size());
  for (std::size_t t = 0; t < tones_Hz.size(); ++t) {
    double gxx = 0, gyy = 0;
    cd gxy = 0;
    const std::size_t nb = xs[t].size();
    for (std::size_t b = 0; b < nb; ++b) {
      gxx += std::norm(xs[t][b]);
      gyy += std::norm(ys[t][b]);
      gxy += std::conj(xs[t][b]) * ys[t][b];
    }
    gxx /= static_cast<double>(nb);
    gyy /= static_cast<double>(nb);
    gxy /= static_cast<double>(nb);
    if (!(gxx > 0))
      throw std::runtime_error(
          fmt::format("signal {} has no power at tone {} Hz: response undefined", x_name, tones_Hz[t]));
    if (!(gyy > 0))
      throw std::runtime_error(
          fmt::format("signal {} has no power at tone {} Hz: H2 undefined", y_name, tones_Hz[t]));
    ToneResponse& r = out[t];
    r.frequency_Hz = tones_Hz[t];
    r.ratio = std::sqrt(gyy / gxx);
    r.h1 = gxy / gxx;
    r.h2 = gyy / std::conj(gxy);
    double ph = std::arg(r.h2) * 180.0 / std::numbers::pi;
    if (ph <= -180.0) ph += 360.0;
    r.phase_deg = ph;
    r.coherence = std::min(1.0, std::norm(gxy) / (gxx * gyy));
    r.amplitude_x = std::sqrt(gxx);
    r.amplitude_y = std::sqrt(gyy);
  }
  return out;
}

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Accumulates |X|^2 (and the cross term) of all blocks by FFT.
struct FftAccumulator {
  Eigen::FFT<double> fft;
  std::vector<double> in;
  std::vector<cd> out;
  std::shared_ptr<const BlockTables> tables;
  Segmentation seg;
  double scale0 = 0, scale = 0;

  FftAccumulator(const Segmentation& s, const SpectralSettings& settings) : seg(s) {
    tables = GetTables(settings.window, settings.symmetry, seg.block_length);
    in.resize(seg.block_length);
    scale0 = tables->acf / static_cast<double>(seg.block_length);
    scale = 2.0 * scale0;
  }
  // One-sided scaled spectrum of block b of x, into `spec` (n_bins).
  void Spectrum(std::span<const double> x, std::size_t b, std::vector<cd>& spec) {
    const double* p = x.data() + b * seg.hop;
    for (std::size_t i = 0; i < seg.block_length; ++i) in[i] = p[i] * tables->w[i];
    fft.fwd(out, in);
    spec.resize(seg.n_bins);
    spec[0] = out[0] * scale0;
    for (std::size_t k = 1; k < seg.n_bins; ++k) spec[k] = out[k] * scale;
  }
};

std::vector<double> BinFrequencies(const Segmentation& seg) {
  std::vector<double> f(seg.n_bins);
  for (std::size_t k = 0; k < seg.n_bins; ++k) f[k] = static_cast<double>(k) * seg.bin_Hz;
  return f;
}

}  // namespace

Window ParseWindow(const std::string& name) {
  const std::string n = Lower(name);
  if (n == "uniform" || n == "rectangular" || n == "none") return Window::Uniform;
  if (n == "hann" || n == "hanning") return Window::Hann;
  if (n == "flattop" || n == "flat-top" || n == "flat_top") return Window::FlatTop;
  throw std::invalid_argument(
      fmt::format("unknown window '{}' (expected uniform, hann or flattop)", name));
}

std::string WindowName(Window w) {
  switch (w) {
    case Window::Uniform: return "uniform";
    case Window::Hann: return "hann";
    case Window::FlatTop: return "flattop";
  }
  return "unknown";
}

std::vector<double> MakeWindow(Window window, std::size_t n, WindowSymmetry symmetry) {
  if (n == 0) throw std::invalid_argument("window length must be >= 1");
  std::vector<double> w(n, 1.0);
  if (window == Window::Uniform || n == 1) return w;
  const double period = symmetry == WindowSymmetry::Symmetric ? static_cast<double>(n - 1)
                                                              : static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(i) / period;
    if (window == Window::Hann) {
      w[i] = 0.5 - 0.5 * std::cos(a);
    } else {  // MATLAB flattopwin coefficients
      constexpr double a0 = 0.21557895, a1 = 0.41663158, a2 = 0.277263158, a3 = 0.083578947,
                       a4 = 0.006947368;
      w[i] = a0 - a1 * std::cos(a) + a2 * std::cos(2 * a) - a3 * std::cos(3 * a) + a4 * std::cos(4 * a);
    }
  }
  return w;
}

double AmplitudeCorrection(std::span<const double> w) {
  if (w.empty()) throw std::invalid_argument("window is empty");
  double sum = 0;
  for (double v : w) sum += v;
  if (!(sum > 0)) throw std::invalid_argument("window has mean <= 0");
  return static_cast<double>(w.size()) / sum;
}

Segmentation ComputeSegmentation(std::size_t n_samples, double fs_Hz, const SpectralSettings& s) {
  CheckSettings(fs_Hz, s);
  Segmentation seg;
  const double n_real = std::round(fs_Hz / s.df_Hz);
  if (n_real < 2)
    throw std::invalid_argument(fmt::format(
        "block length fs/df = {}/{} is below 2 samples", fs_Hz, s.df_Hz));
  seg.block_length = static_cast<std::size_t>(n_real);
  if (n_samples < seg.block_length)
    throw std::invalid_argument(fmt::format(
        "record of {} samples ({} s) is shorter than one block of N = {} samples (1/df = {} s)",
        n_samples, static_cast<double>(n_samples) / fs_Hz, seg.block_length, 1.0 / s.df_Hz));
  seg.hop = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::round(static_cast<double>(seg.block_length) * (1.0 - s.overlap))));
  seg.n_blocks = (n_samples - seg.block_length) / seg.hop + 1;
  seg.used_samples = (seg.n_blocks - 1) * seg.hop + seg.block_length;
  seg.bin_Hz = fs_Hz / static_cast<double>(seg.block_length);
  seg.n_bins = seg.block_length % 2 == 0 ? seg.block_length / 2 + 1 : (seg.block_length + 1) / 2;
  return seg;
}

std::size_t ToneBin(double tone_Hz, double fs_Hz, const Segmentation& seg, const SpectralSettings& s) {
  if (!(tone_Hz > 0) || !std::isfinite(tone_Hz))
    throw std::invalid_argument(fmt::format("tone {} Hz must be > 0", tone_Hz));
  if (tone_Hz >= fs_Hz / 2)
    throw std::invalid_argument(fmt::format("tone {} Hz is at or above Nyquist ({} Hz at fs = {} Hz)",
                                            tone_Hz, fs_Hz / 2, fs_Hz));
  const double k = std::round(tone_Hz / seg.bin_Hz);
  const double dist = std::abs(k * seg.bin_Hz - tone_Hz);
  if (dist > s.tone_tolerance_Hz * (1 + 1e-12) || k < 1)
    throw std::invalid_argument(fmt::format(
        "tone {} Hz is off the bin grid: nearest bin {:.10g} Hz is {:.6g} Hz away (df = {:.10g} Hz, "
        "tolerance {} Hz)",
        tone_Hz, k * seg.bin_Hz, dist, seg.bin_Hz, s.tone_tolerance_Hz));
  return static_cast<std::size_t>(k);
}

std::vector<cd> LinearSpectrum(std::span<const double> block, Window w, WindowSymmetry symmetry) {
  if (block.empty()) throw std::invalid_argument("linear spectrum of an empty block");
  Segmentation seg;
  seg.block_length = block.size();
  seg.hop = block.size();
  seg.n_blocks = 1;
  seg.used_samples = block.size();
  seg.n_bins = block.size() % 2 == 0 ? block.size() / 2 + 1 : (block.size() + 1) / 2;
  SpectralSettings s;
  s.window = w;
  s.symmetry = symmetry;
  FftAccumulator acc(seg, s);
  std::vector<cd> spec;
  acc.Spectrum(block, 0, spec);
  return spec;
}

AutoSpectrum ComputeAutoSpectrum(std::span<const double> x, double fs_Hz, const SpectralSettings& s) {
  AutoSpectrum r;
  r.segmentation = ComputeSegmentation(x.size(), fs_Hz, s);
  const auto& seg = r.segmentation;
  r.frequency_Hz = BinFrequencies(seg);
  r.gxx.assign(seg.n_bins, 0.0);
  FftAccumulator acc(seg, s);
  std::vector<cd> spec;
  for (std::size_t b = 0; b < seg.n_blocks; ++b) {
    acc.Spectrum(x, b, spec);
    for (std::size_t k = 0; k < seg.n_bins; ++k) r.gxx[k] += std::norm(spec[k]);
  }
  for (auto& g : r.gxx) g /= static_cast<double>(seg.n_blocks);
  return r;
}

AveragedSpectra ComputeAveragedSpectra(std::span<const double> x, std::span<const double> y,
                                       double fs_Hz, const SpectralSettings& s) {
  CheckEqualLengths(x.size(), y.size(), "x", "y");
  AveragedSpectra r;
  r.segmentation = ComputeSegmentation(x.size(), fs_Hz, s);
  const auto& seg = r.segmentation;
  r.frequency_Hz = BinFrequencies(seg);
  r.gxx.assign(seg.n_bins, 0.0);
  r.gyy.assign(seg.n_bins, 0.0);
  r.gxy.assign(seg.n_bins, cd(0));
  FftAccumulator acc(seg, s);
  std::vector<cd> sx, sy;
  for (std::size_t b = 0; b < seg.n_blocks; ++b) {
    acc.Spectrum(x, b, sx);
    acc.Spectrum(y, b, sy);
    for (std::size_t k = 0; k < seg.n_bins; ++k) {
      r.gxx[k] += std::norm(sx[k]);
      r.gyy[k] += std::norm(sy[k]);
      r.gxy[k] += std::conj(sx[k]) * sy[k];
    }
  }
  const double inv = 1.0 / static_cast<double>(seg.n_blocks);
  for (std::size_t k = 0; k < seg.n_bins; ++k) {
    r.gxx[k] *= inv;
    r.gyy[k] *= inv;
    r.gxy[k] *= inv;
  }
  return r;
}

std::vector<ToneResponse> ComputeToneResponse(std::span<const double> x, std::span<const double> y,
                                              double fs_Hz, std::span<const double> tones_Hz,
                                              const SpectralSettings& settings) {
  CheckEqualLengths(x.size(), y.size(), "x", "y");
  const ToneKernels k = MakeKernels(x.size(), fs_Hz, tones_Hz, settings);
  return Combine(SpectraAtTones(x, k), SpectraAtTones(y, k), tones_Hz, "x", "y");
}

RecordResponse ComputeRecordResponse(const RecordSignals& rec, const SpectralSettings& settings) {
  const std::size_t n = rec.t_in_Nm.size();
  CheckEqualLengths(n, rec.t_out_Nm.size(), "t_in", "t_out");
  if (!rec.s_in_rpm.empty()) CheckEqualLengths(n, rec.s_in_rpm.size(), "t_in", "s_in");
  if (!rec.s_out_rpm.empty()) CheckEqualLengths(n, rec.s_out_rpm.size(), "t_in", "s_out");
  const ToneKernels k = MakeKernels(n, rec.fs_Hz, rec.tones_Hz, settings);
  RecordResponse r;
  const ToneSpectra ti = SpectraAtTones(rec.t_in_Nm, k);
  const ToneSpectra to = SpectraAtTones(rec.t_out_Nm, k);
  r.t_out_t_in = Combine(ti, to, rec.tones_Hz, "t_in", "t_out");
  ToneSpectra si, so;
  if (!rec.s_in_rpm.empty()) si = SpectraAtTones(rec.s_in_rpm, k);
  if (!rec.s_out_rpm.empty()) {
    so = SpectraAtTones(rec.s_out_rpm, k);
    r.s_out_t_in = Combine(ti, so, rec.tones_Hz, "t_in", "s_out");
  }
  if (!rec.s_in_rpm.empty()) {
    r.t_out_s_in = Combine(si, to, rec.tones_Hz, "s_in", "t_out");
    if (!rec.s_out_rpm.empty()) r.s_out_s_in = Combine(si, so, rec.tones_Hz, "s_in", "s_out");
  }
  return r;
}

std::vector<double> UnwrapPhaseDeg(std::span<const double> phase_deg) {
  std::vector<double> out(phase_deg.begin(), phase_deg.end());
  double offset = 0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    const double d = phase_deg[i] - phase_deg[i - 1];
    // MATLAB unwrap: a jump larger than pi is reduced by the multiple of 2 pi that brings it
    // into [-pi, pi].
    if (std::abs(d) > 180.0) offset -= 360.0 * std::round(d / 360.0);
    out[i] = phase_deg[i] + offset;
  }
  return out;
}

}  // namespace ttfit::signal
