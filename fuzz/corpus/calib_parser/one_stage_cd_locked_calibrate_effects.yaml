# Calibration of the locked one-stage conventional damper with a model that contains the
# hardware's effect classes (model_effects.yaml: two sticking spring segments with friction
# tables, damper friction knots at the test speeds, started from the baseline / nominal guesses)
# against the shipped virtual-test campaign. Issue goal at every speed: fn error < 1 %, zeta
# error < 5 %, friction knots within 10 % (tests/estimation/calibration/shipped_campaigns_test.cpp).
#   ttfit fit configs/campaigns/one_stage_cd_locked/calibrate_effects.yaml --out out/one_stage_cd_effects
# No stiffness prior: Table 3.9 gives no tolerance for this damper (Table 3.1: 3 Nm/deg), and the
# three series parts have no nominal values of their own. Objective as calibrate.yaml plus the
# modal terms; mode_gate 0.3 because the test's mode moves 17 % (1200 -> 1500 rpm) and 23 %
# (1500 -> 2000 rpm), beyond the default tracking gate of 15 %.
#
# The two sticking tables are monotone (the centrifugal normal load rises with speed) and the
# segment that sticks last has the lower friction at every speed (stick_fric2 at_most stick_fric):
# without these the fit swapped the two segments (their stiffnesses and tables) and let a table
# fall with speed (stick_fric 0 / 24.8 / 9.6 Nm at 750 / 1200 / 1500 rpm).
#
# RESULT (linear describing-function fit from the initial values, 5.5 s, cost 55.1):
# the issue goals are NOT met by the linear fit alone.
#   speed rpm        750     1200     1500     2000
#   fn err %       +0.10    -2.84    -0.86    +1.65
#   zeta err %     +0.52    -0.17    +0.04    none (the model TTFRF has no half-power zeta)
#   stick_fric     0.4 / 20.1 / 53.5 / 300 (bound) Nm     truth 0 / 20 / 60 / 100
#   stick_fric2    0.4 / 6.1 / 10.7 / 300 (bound) Nm      truth 0 / 3 / 9.5 / 55
#   damper_fric    3.6 / 8.5 / 14.1 / 22.4 Nm             truth 4 / 10 / 15 / 20
#   stiffness free / seg 1 / seg 2: 10.6 / 14.3 / 17.3 Nm/deg (truth 11 / 13.75 / 17), damping
#   0.201 Nm/rpm (truth 0.2)
# Why: the describing function of the truth itself misses the time-domain data by fn -2.5 % at
# 1200 rpm and has no lower half-power point at 2000 rpm (configs/campaigns/README.md), where
# both segments slip partly / the second sticks intermittently; the zeta term there is a
# constant penalty without gradient; with both segments stuck (knots at the 300 Nm bound) the
# 2000 rpm knots are not identified. On describing-function data of the truth (the shipped
# tones and coherence, TTFRF replaced by the truth's DF TTFRF, magnitude only) the same CALIB
# recovers every stiffness within 0.2 % and every knot within 1 % except the (nearly) stuck
# 2000 rpm ones (+14 / -4.7 %, where the held coil-inertia estimate's error goes); with the
# truth's coil inertia every knot is within 2.5 % (shipped_campaigns_test.cpp).
# RESULT (time-domain polish, the polish: block below, method surrogate; measured with this file:
# 15.6 min in all with other work running alongside, 152 virtual tests of ~38 single-tone
# records per point, converged after 12 steps). Time-domain cost 2.764 at the linear optimum
# -> 0.370 / 0.114 / 0.0329 / 0.0115 / 0.00571 / 0.00468 / 0.00465 after steps 1-7 (5.8 min),
# then trust-region steps to 0.00450; the virtual test at the truth's values (coil inertia
# 0.0025, damping refitted) gives 0.00571.
#   speed rpm        750     1200     1500     2000
#   fn err %       -0.00    -0.12    +0.03    -0.10     goal < 1 %: met
#   zeta err %     -0.01    +0.10    -0.01    +0.17     goal < 5 %: met
#   stick_fric     0 / 20.04 / 60.16 / 127.5 Nm     truth 0 / 20 / 60 / 100: +0.2 / +0.3 / +27 %
#   stick_fric2    0 / 3.09 / 9.59 / 53.61 Nm       truth 0 / 3 / 9.5 / 55:  +3.1 / +0.9 / -2.5 %
#   damper_fric    3.98 / 9.96 / 14.95 / 20.20 Nm  truth 4 / 10 / 15 / 20:  -0.4 / -0.4 / -0.3 / +1.0 %
#   stiffness free / seg 1 / seg 2: 11.01 / 13.79 / 16.92 Nm/deg (truth 11 / 13.75 / 17: +0.1 /
#   +0.3 / -0.5 %), damping 0.1995 Nm/rpm (0.2, -0.3 %)
# Every knot within 10 % but the 2000 rpm knot of the segment that sticks first (+27 %, s.e.
# 12.1 Nm, ten times any other knot's): there that segment is (nearly) stuck through the test
# (truth.yaml: at 2000 rpm ~11 Nm/deg, the free part alone), so the response barely depends on
# a friction above the torque it carries, and the data bound it mainly from below. The LM polish (method lm,
# jacobian linear) from the same linear fit needed 40 iterations and 456 virtual tests (42 min
# with a second fit running) to reach cost 0.00769, still falling, both 2000 rpm knots ~70.6 Nm.
description: one_stage_cd_locked, model with two sticking spring segments and per-speed friction, linear fit 1.5-12 Hz
model: model_effects.yaml
dataset: ../../../datasets/one_stage_cd_locked.h5
plan: plan.yaml
points: all
bands: [1.5, 12]
parameters:
  - {path: damper.stiffness, lower: 2 Nm/deg, upper: 60 Nm/deg}
  - {path: damper_stick.stiffness, lower: 2 Nm/deg, upper: 60 Nm/deg}
  - {path: damper_stick2.stiffness, lower: 2 Nm/deg, upper: 60 Nm/deg}
  - {path: damper_damping.damping, lower: 0 Nm/rpm, upper: 2 Nm/rpm}
tables:
  - {path: stick_fric.torque, lower: 0 Nm, upper: 300 Nm, monotone: true}
  - {path: stick_fric2.torque, lower: 0 Nm, upper: 300 Nm, monotone: true, at_most: stick_fric.torque}
  - {path: damper_fric.torque, lower: 0 Nm, upper: 80 Nm}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  mode_band: [3, 10]
  mode_gate: 0.3
mode: linear
# One start (the initial values): of 4 starts, start 3 ends at a lower linear cost (46.8 vs
# 54.4) in another basin whose virtual test misses the data far more (time-domain cost 64 vs
# 2.76 from start 1), and the polish needs start 1's basin.
solver: {multistart: 1, seed: 1, threads: 2}
# Then the virtual test of the plan (stepped sine, 1.5-12 Hz) from the linear optimum, by
# surrogate steps (docs/calibration_format.md, "Time mode").
polish: {mode: time, method: surrogate, max_iterations: 12}
targets: {fn_pct: 1, zeta_pct: 5}
