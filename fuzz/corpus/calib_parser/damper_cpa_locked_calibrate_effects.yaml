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
# RESULT (time-domain polish, the polish: block below, method surrogate; measured with this file:
# 17 min on 2 cores, 108 virtual tests of 26 records per point; the virtual test of the linear
# optimum itself misses the data by fn -2.8 % at 1200 rpm and zeta -43 / -25 % at 1800 / 2000
# rpm). Time-domain cost 56.0 -> 20.5 -> 16.7 in two surrogate steps; the third cannot move, so
# LM (jacobian: linear) takes over: 16.7 -> 0.327 -> 0.0064 -> 0.00164 -> 0.00162 at the
# 15-iteration limit (NOT CONVERGED, exit 1; the cost still falls ~0.1-0.5 % per iteration):
#   speed rpm                 1200     1500     1800     2000
#   fn err %                 -0.01    -0.01    -0.01    +0.00    goal < 1 %: met
#   zeta err %               -0.01    -0.07    -0.05    +0.13    goal < 5 %: met
#   arc_guide_fric Nm        14.07    23.10    38.11    37.10    truth 14 / 23 / 38 / 37
#     error                  +0.5 %   +0.4 %   +0.3 %   +0.3 %   goal 10 %: met
#   arc_stick_fric Nm        71.88    111.69   161.90   200.34   truth 72 / 112 / 162 / 200
#     error                  -0.2 %   -0.3 %   -0.1 %   +0.2 %   goal 10 %: met
#   arc 62.99 + 135.84 Nm/deg (truth 63 + 135.5), straight 54.84 Nm/deg (55), straight friction
#   1.968 Nm (2, -1.6 %), straight damping 0.0411 Nm/rpm (0.04, +2.7 %; r = -0.96 with the
#   straight friction). LM alone from the linear optimum (method lm: 48 virtual tests, 8 min)
#   converged at cost 0.334 with the straight friction +14 %, the straight damping -63 % and
#   the sticking knots -8.6...+1.7 %: the two surrogate steps move the fit into a better basin.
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
# Then the virtual test of the plan around the damper mode (10-15 Hz: 26 records per point, CVODE
# BDF for the CPA), from the linear optimum, CPA order and damping held at the linear fit (the
# anti-resonance that fixes them lies outside 10-15 Hz). See RESULT (time-domain polish) above.
polish:
  mode: time
  bands: [10, 15]
  hold: [cpa.order, cpa.damping]
  objective: {magnitude_db: 1, fn: 1000, zeta: 300, mode_band: [10, 15]}
  method: surrogate
  max_iterations: 15
targets: {fn_pct: 1, zeta_pct: 5}
