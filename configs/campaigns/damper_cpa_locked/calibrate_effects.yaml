# Calibration of the locked damper with CPA with a model that contains the hardware's effect
# classes (model_effects.yaml: sticking arc-spring segment with a friction table, arc guide
# friction table, CPA damping table, knots at the test speeds, started from the baseline /
# nominal guesses) against the shipped virtual-test campaign. Issue goal at every speed: fn error
# < 1 %, zeta error < 5 %, friction knots within 10 % (tests/estimation/calibration/shipped_campaigns_test.cpp).
#   ttfit fit configs/campaigns/damper_cpa_locked/calibrate_effects.yaml --out out/damper_cpa_effects
# Free parameters as calibrate.yaml (CPA order, straight spring, damping and friction) plus the
# two parts of the arc and the three tables. No stiffness prior: Table 3.9's 43 +- 2.5 Nm/deg
# is the tolerance of the whole arc, i.e. of the two parts in series, which a prior on one
# parameter cannot express. Modal weights fn 10000, zeta 3000: with calibrate.yaml's 1000 / 100
# the fit trades zeta for magnitude (zeta -7.4 / +5.4 / +12.6 / +10.1 %); 1000 / 300 still
# misses at 1200/1800 rpm (-5.1 / +5.6 %). Start 1 is the best of 3 (cost 15.42; the
# Latin-hypercube starts end at 15.42 and 163), so the test runs one start (1.6-6 s, machine load).
#
# RESULT (linear describing-function fit, 3 starts 27 s, 1 start 1.6-6 s, rms 0.31 dB):
#   speed rpm                 1200     1500     1800     2000
#   fn err %                 +0.29    +0.99    -0.74    -0.03    goal < 1 %: met (1500 rpm barely)
#   zeta err %               -1.00    +0.31    +0.74    +0.55    goal < 5 %: met
#   arc_guide_fric Nm        13.17    20.23    31.81    32.91    truth 14 / 23 / 38 / 37
#     error                  -5.9 %  -12.0 %  -16.3 %  -11.1 %   goal 10 %: NOT met at 1500-2000
#   arc_stick_fric Nm        58.3     116.4    219      467      truth 72 / 112 / 162 / 200
#     error                  -19 %    +4.0 %   +35 %    +134 %   goal 10 %: NOT met at 1200, 1800, 2000
#   arc 61.7 + 132.5 Nm/deg (truth 63 + 135.5), straight 56.2 Nm/deg (55), 0.061 Nm/rpm (0.04),
#   straight friction 1.93 Nm (2), CPA order 1.9323 (1.935), CPA damping 3.03 / 3.18 / 2.11 /
#   2.79 e-3 Nm s/rad (truth 3 / 3 / 2 / 2.67 e-3).
# Why the knots miss: not identifiability. The same CALIB fitted to describing-function data of
# the truth (test DamperCpaLockedRecoversTheTruthFromDescribingFunctionData) recovers every
# friction knot within 0.6 % (the stuck segment's 1800/2000 rpm knots within 3.1 %) and fn/zeta
# within 0.01 / 0.09 %. The shipped data are time-domain: there the stick-slip damps less than
# the describing function predicts (the truth's DF TTFRF has zeta 0.157 / 0.153 at 1800 / 2000
# rpm against 0.119 / 0.109 in the data, configs/campaigns/README.md), so a DF model matching the
# data's zeta needs less guide friction (-11 to -16 %), and the stuck-segment knots, which act
# only through their small residual slip, absorb the rest.
# Time-mode polish (measured): mode: time from the fitted_model.yaml of this fit run with fn /
# zeta weights 3000 / 3000 (same basin: guide 13.03 / 20.13 / 32.21 / 32.97 Nm, stick 58.8 /
# 116 / 249 / 500 Nm, fn within 1.03 %, zeta within 1.0 %), only the four guide knots free, band 11.8-13.0 Hz (7 single-tone records per point), magnitude term,
# 6 LM iterations: cost 8.27 -> 0.583, 220 point evaluations, 1005 s wall on the shared 2-core
# machine. Guide knots 11.27 / 21.63 / 39.22 / 39.55 Nm (-19.5 / -6.0 / +3.2 / +6.9 %): the time
# domain moves the 1500-2000 rpm knots within 10 %, but with the other parameters held at their
# DF values the 1200 rpm knot goes to -19.5 % (the stick friction there, 58 vs 72 Nm, lets the
# segment slip and supply that hysteresis). A time polish of all 18 parameters (all tones of the
# band: ~4.5x the Jacobian columns per iteration, more iterations) would take hours here; the
# first full attempt (13 parameters, 11.4-13.4 Hz) needed 8 min for its first Jacobian alone.
# With `polish: {mode: time, jacobian: linear, bands: [[10, 15], [36, 68]]}` (all 18
# parameters, this objective, describing-function Jacobian, one virtual test per point and
# iteration) the time-domain cost went 405 -> 154 -> 143 -> 134 -> 126 in 4 iterations (~4 min
# each, 19 min in all, stopped there): the DF Jacobian of the sticking friction mispredicts the
# time-domain sensitivities, so the steps stay short; not run to the end, not in this CALIB.
description: damper_cpa_locked, model with sticking arc segment, guide friction and CPA damping table, linear fit 3-80 Hz
model: model_effects.yaml
dataset: ../../../datasets/damper_cpa_locked.h5
plan: plan.yaml
points: all
bands: [3, 80]
parameters:
  - {path: arc_spring.stiffness, lower: 20 Nm/deg, upper: 300 Nm/deg}
  - {path: arc_stick.stiffness, lower: 20 Nm/deg, upper: 300 Nm/deg}
  - {path: straight_spring.stiffness, initial: 55 Nm/deg, lower: 20 Nm/deg, upper: 120 Nm/deg}
  - {path: straight_damping.damping, lower: 0 Nm/rpm, upper: 1 Nm/rpm}
  - {path: straight_fric.torque, lower: 0 Nm, upper: 40 Nm}
  - {path: cpa.order, initial: 2, lower: 1.8, upper: 2.1}
tables:
  - {path: arc_stick_fric.torque, lower: 0 Nm, upper: 500 Nm}
  - {path: arc_guide_fric.torque, lower: 0 Nm, upper: 100 Nm}
  - {path: cpa.damping, lower: 1e-5 Nm s/rad, upper: 0.05 Nm s/rad, scale: log}
objective:
  magnitude_db: 1
  fn: 10000
  zeta: 3000
  antiresonance_order: 1000
  mode_band: [6, 20]
  antiresonance_band: [30, 75]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 1, zeta_pct: 5}
