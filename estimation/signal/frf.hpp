// Tone-by-tone frequency response of one record, processed as the lab does (dissertation
// appendix A.1, ../shared/design/data.md): blocks of N = fs/df samples with overlap, window
// with amplitude correction, one-sided linear spectra, averaged autopower and crosspower, and
// at each tone: TTFRF = sqrt(Gyy/Gxx), H1 = Gxy/Gxx, H2 = Gyy/Gyx, phase from H2, coherence.
// Pure signal processing: knows nothing of models.
#pragma once

#include <complex>
#include <span>
#include <string>
#include <vector>

namespace ttfit::signal {

enum class Window { Uniform, Hann, FlatTop };

// Parses "uniform" | "hann" | "flattop" (case-insensitive); throws std::invalid_argument.
Window ParseWindow(const std::string& name);
std::string WindowName(Window w);

struct SpectralSettings {
  double df_Hz = 0.1;               // frequency resolution: block length N = fs/df samples
  double overlap = 0.5;             // block overlap fraction, 0 <= overlap < 1
  Window window = Window::Hann;
  double tone_tolerance_Hz = 0.01;  // a tone must lie within this of a bin, else an error
};

// Response of output y to input x at one tone.
struct ToneResponse {
  double frequency_Hz = 0;
  double ratio = 0;                 // sqrt(Gyy/Gxx): the TTFRF when x = T_in, y = T_out
  std::complex<double> h1;          // Gxy/Gxx
  std::complex<double> h2;          // Gyy/Gyx
  double phase_deg = 0;             // arg(H2) in degrees, (-180, 180]
  double coherence = 0;             // |Gxy|^2/(Gxx Gyy), 0..1
  double amplitude_x = 0;           // averaged linear-spectrum amplitude of x at the tone
  double amplitude_y = 0;           // (peak amplitude, same unit as the signal)
};

// Processes one record of input x and output y sampled at fs_Hz at the given tones.
// Throws std::invalid_argument for: record shorter than one block, a tone off the bin grid
// (farther than tone_tolerance_Hz from k*df), a tone at or above Nyquist, unequal lengths.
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

RecordResponse ComputeRecordResponse(const RecordSignals& record, const SpectralSettings& settings);

}  // namespace ttfit::signal
