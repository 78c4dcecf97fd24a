// Tone-by-tone frequency response of one record, processed as the lab does (dissertation
// appendix A.1, docs/design/data.md): blocks of N = fs/df samples with overlap, window
// with amplitude correction, one-sided linear spectra, averaged autopower and crosspower, and
// at each tone: TTFRF = sqrt(Gyy/Gxx), H1 = Gxy/Gxx, H2 = Gyy/Gyx, phase from H2, coherence.
// Pure signal processing: knows nothing of models.
//
// Conventions (identical to the lab's MATLAB AvgAutopower/AvgCrossPower/DSP_fft/TC_extract):
//  * N = round(fs/df). The bin spacing is fs/N (== df whenever fs/df is an integer).
//  * Blocks start at 0, hop, 2*hop, ... with hop = round(N*(1-overlap)) (>= 1), as long as the
//    block fits. MATLAB reshapes the record into Ntot/N aligned blocks plus Ntot/N-1 blocks
//    shifted by N/2 (overlap 0.5), which is the same set of blocks; MATLAB fails when Ntot is
//    not a multiple of N, here the samples after the last whole block are not used
//    (Segmentation::used_samples says how many are). No detrending, no mean removal.
//  * Windows: MATLAB's hann(N) and flattopwin(N), which are *symmetric* (period N-1) by
//    default; WindowSymmetry::Periodic gives the DFT-even (period N) variants.
//  * Linear spectrum of a block b: X = FFT(b.*w)/N * (1/mean(w)), one-sided (bins 0..N/2 for
//    even N, 0..(N-1)/2 for odd N), bins 1..end doubled (MATLAB doubles the Nyquist bin too).
//    A sine of amplitude A on a bin gives |X| = A there (exactly so for any window: the
//    correction 1/mean(w) normalises the window's own DC gain; what remains is leakage from
//    the other spectral lines, zero for the uniform window and for periodic Hann/flat-top at
//    >= 2 / >= 5 bins distance, O(1/(N*d)) for the symmetric ones).
//  * Gxx = <|X|^2>, Gxy = <conj(X) Y>, Gyx = conj(Gxy), averaged over all blocks.
//  * A tone is taken at the nearest bin k = round(f/(fs/N)); |k*fs/N - f| must be <=
//    tone_tolerance_Hz (TC_extract uses +-0.01 Hz), else std::invalid_argument.
#pragma once

#include <complex>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace ttfit::signal {

enum class Window { Uniform, Hann, FlatTop };

// Symmetric = MATLAB's default hann(N)/flattopwin(N) (period N-1, as the lab processed);
// Periodic = period N (no leakage at integer bin distances >= 2 (Hann) or >= 5 (flat-top)).
enum class WindowSymmetry { Symmetric, Periodic };

// Parses "uniform" | "hann" | "flattop" (case-insensitive; "hanning", "flat-top", "flat_top"
// and "rectangular" are accepted too); throws std::invalid_argument.
Window ParseWindow(const std::string& name);
std::string WindowName(Window w);

struct SpectralSettings {
  double df_Hz = 0.1;               // frequency resolution: block length N = fs/df samples
  double overlap = 0.5;             // block overlap fraction, 0 <= overlap < 1
  Window window = Window::Hann;
  double tone_tolerance_Hz = 0.01;  // a tone must lie within this of a bin, else an error
  WindowSymmetry symmetry = WindowSymmetry::Symmetric;  // MATLAB default
};

// Window samples w[0..n-1]. Hann: 0.5 - 0.5 cos(2 pi i/P); flat-top (MATLAB flattopwin):
// a0 - a1 cos + a2 cos 2 - a3 cos 3 + a4 cos 4 of 2 pi i/P, with P = n-1 (symmetric) or n
// (periodic). n = 1 gives {1}. Throws std::invalid_argument for n = 0.
std::vector<double> MakeWindow(Window w, std::size_t n,
                               WindowSymmetry symmetry = WindowSymmetry::Symmetric);
// Amplitude correction factor 1/mean(w).
double AmplitudeCorrection(std::span<const double> w);

// How a record of n_samples is cut into blocks. Throws std::invalid_argument (one line) for
// fs <= 0, df <= 0, overlap outside [0, 1), N < 2, or a record shorter than one block.
struct Segmentation {
  std::size_t block_length = 0;     // N = round(fs/df)
  std::size_t hop = 0;              // round(N*(1-overlap))
  std::size_t n_blocks = 0;         // floor((n_samples - N)/hop) + 1
  std::size_t used_samples = 0;     // (n_blocks-1)*hop + N; the rest of the record is unused
  double bin_Hz = 0;                // fs/N
  std::size_t n_bins = 0;           // one-sided bins: N/2+1 (even N) or (N+1)/2 (odd N)
};
Segmentation ComputeSegmentation(std::size_t n_samples, double fs_Hz, const SpectralSettings& s);

// Bin index of a tone: round(tone/bin_Hz). Throws std::invalid_argument naming the tone when it
// is <= 0, at or above Nyquist (fs/2), or farther than tone_tolerance_Hz from that bin.
std::size_t ToneBin(double tone_Hz, double fs_Hz, const Segmentation& seg,
                    const SpectralSettings& s);

// One-sided linear spectrum (see conventions above) of one block (its length is N), by FFT.
std::vector<std::complex<double>> LinearSpectrum(std::span<const double> block, Window w,
                                                 WindowSymmetry symmetry = WindowSymmetry::Symmetric);

// Full averaged spectra over all blocks of a record, by FFT (Eigen's kissfft, any N): for
// plots and for finding spectral lines that were not excited (imbalance, controller modes).
struct AutoSpectrum {
  std::vector<double> frequency_Hz;  // k * fs/N, k = 0..n_bins-1
  std::vector<double> gxx;           // <|X|^2>, unit^2 (peak amplitude squared at a line)
  Segmentation segmentation;
};
AutoSpectrum ComputeAutoSpectrum(std::span<const double> x, double fs_Hz, const SpectralSettings& s);

struct AveragedSpectra {
  std::vector<double> frequency_Hz;
  std::vector<double> gxx, gyy;
  std::vector<std::complex<double>> gxy;  // <conj(X) Y>; Gyx = conj(Gxy)
  Segmentation segmentation;
};
// Throws std::invalid_argument for unequal lengths and the segmentation errors.
AveragedSpectra ComputeAveragedSpectra(std::span<const double> x, std::span<const double> y,
                                       double fs_Hz, const SpectralSettings& s);

// Response of output y to input x at one tone.
struct ToneResponse {
  double frequency_Hz = 0;
  double ratio = 0;                 // sqrt(Gyy/Gxx): the TTFRF when x = T_in, y = T_out
  std::complex<double> h1;          // Gxy/Gxx
  std::complex<double> h2;          // Gyy/Gyx
  double phase_deg = 0;             // arg(H2) in degrees, (-180, 180]
  double coherence = 0;             // |Gxy|^2/(Gxx Gyy), 0..1
  double amplitude_x = 0;           // averaged linear-spectrum amplitude of x at the tone
  double amplitude_y = 0;           // (peak amplitude, same unit as the signal): sqrt(Gxx), sqrt(Gyy)
};

// Processes one record of input x and output y sampled at fs_Hz at the given tones.
// Throws std::invalid_argument for: record shorter than one block, a tone off the bin grid
// (farther than tone_tolerance_Hz from k*df), a tone at or above Nyquist, unequal lengths.
// Throws std::runtime_error when x or y has exactly zero power at a tone (H undefined).
// Results are in the order of tones_Hz. Uses a single-bin DFT per tone (exact twiddle table,
// window cached per N): O(n_tones * n_blocks * N).
std::vector<ToneResponse> ComputeToneResponse(std::span<const double> x, std::span<const double> y,
                                              double fs_Hz, std::span<const double> tones_Hz,
                                              const SpectralSettings& settings);

// The four signals of a rig record (torques in Nm, speeds in rpm).
struct RecordSignals {
  double fs_Hz = 0;
  std::vector<double> tones_Hz;
  std::vector<double> t_in_Nm, t_out_Nm, s_in_rpm, s_out_rpm;  // s_* may be empty
};

// The lab's four transfer paths at each tone of a record.
struct RecordResponse {
  std::vector<ToneResponse> t_out_t_in;   // TTFRF (Nm/Nm)
  std::vector<ToneResponse> s_out_t_in;   // rpm/Nm   (empty when speeds are absent)
  std::vector<ToneResponse> t_out_s_in;   // Nm/rpm
  std::vector<ToneResponse> s_out_s_in;   // rpm/rpm
};

// Each path is computed when both of its signals are non-empty (t_in and t_out are required).
// The spectrum of each signal at each tone is computed once and shared by the paths.
RecordResponse ComputeRecordResponse(const RecordSignals& record, const SpectralSettings& settings);

// MATLAB unwrap() of a phase sequence in degrees (jumps > 180 deg are removed by +-360).
std::vector<double> UnwrapPhaseDeg(std::span<const double> phase_deg);

}  // namespace ttfit::signal
