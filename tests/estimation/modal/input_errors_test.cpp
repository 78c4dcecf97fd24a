// Bad input: std::invalid_argument with one pinned line naming the function, array and row.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "estimation/modal/modal.hpp"

namespace ttfit::modal {
namespace {

template <class F>
std::string Message(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no invalid_argument";
}

const std::vector<double> kF{1, 2, 3, 4, 5, 6, 7};
const std::vector<double> kM{1, 2, 4, 8, 4, 2, 1};

TEST(ModalInput, PinnedMessages) {
  const std::vector<double> empty;
  EXPECT_EQ(Message([&] { ComputeHalfPower({empty, empty}); }),
            "ComputeHalfPower: frequency_Hz is empty");
  const std::vector<double> short_m{1, 2};
  EXPECT_EQ(Message([&] { ComputeHalfPower({kF, short_m}); }),
            "ComputeHalfPower: magnitude has 2 values but frequency_Hz has 7");
  const std::vector<double> bad_f{1, 2, 3, 3, 5, 6, 7};
  EXPECT_EQ(Message([&] { ComputeHalfPower({bad_f, kM}); }),
            "ComputeHalfPower: frequency_Hz[3] = 3 is not greater than frequency_Hz[2] = 3 "
            "(frequencies must be strictly increasing)");
  const std::vector<double> neg_m{1, 2, 4, -8, 4, 2, 1};
  EXPECT_EQ(Message([&] { ComputeRationalFit({kF, neg_m}); }),
            "ComputeRationalFit: magnitude[3] = -8 is not a finite positive number");
  const std::vector<double> coh{1, 1, 1, 1.5, 1, 1, 1};
  EXPECT_EQ(Message([&] { FindPeaks({kF, kM, {}, coh}); }),
            "FindPeaks: coherence[3] = 1.5 is outside [0, 1]");
  const std::vector<double> ph{0, 0};
  EXPECT_EQ(Message([&] { ComputeRationalFit({kF, kM, ph}); }),
            "ComputeRationalFit: phase_deg has 2 values but frequency_Hz has 7");
  HalfPowerOptions o;
  o.band = FrequencyBand{5, 5};
  EXPECT_EQ(Message([&] { ComputeHalfPower({kF, kM}, o); }),
            "ComputeHalfPower: empty band [5, 5] Hz (lo must be below hi)");
  o.band = FrequencyBand{3.5, 4.5};
  EXPECT_EQ(Message([&] { ComputeHalfPower({kF, kM}, o); }),
            "ComputeHalfPower: band [3.5, 4.5] Hz holds 1 tones, need at least 3");
  EXPECT_EQ(Message([&] { ComputeAntiResonance({kF, kM}, 0); }),
            "ComputeAntiResonance: speed_rpm = 0 must be a finite positive number");
  AntiResonanceOptions a;
  a.band = FrequencyBand{1, 7};
  a.order_band = FrequencyBand{1, 2};
  EXPECT_EQ(Message([&] { ComputeAntiResonance({kF, kM}, 1200, a); }),
            "ComputeAntiResonance: give band (Hz) or order_band (orders), not both");
  const std::vector<double> low_coh{0.1, 0.1, 0.9, 0.9, 0.1, 0.1, 0.1};
  HalfPowerOptions c;
  c.min_coherence = 0.5;
  EXPECT_EQ(Message([&] { ComputeHalfPower({kF, kM, {}, low_coh}, c); }),
            "ComputeHalfPower: 2 of 7 tones have coherence >= 0.5, need at least 3");
  CutoffOptions k;
  k.gain_mode = LowFrequencyGainMode::ZeroHzExtrapolation;
  k.gain_band_max_Hz = 1.5;
  EXPECT_EQ(Message([&] { ComputeCutoff({kF, kM}, k); }),
            "ComputeCutoff: 1 tones at or below gain_band_max_Hz = 1.5 Hz, need at least 2");
  const std::vector<double> f2{1, 2}, m2{1, 2};
  EXPECT_EQ(Message([&] { ComputeCutoff({f2, m2}); }), "ComputeCutoff: 2 tones, need at least 3");
}

TEST(ModalInput, StatusNames) {
  EXPECT_EQ(ToString(ModalStatus::Ok), "ok");
  EXPECT_EQ(ToString(ModalStatus::LowerPointOutsideData), "lower_point_outside_data");
  EXPECT_EQ(ToString(ModalStatus::CutoffNotReached), "cutoff_not_reached");
}

}  // namespace
}  // namespace ttfit::modal
