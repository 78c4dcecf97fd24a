# The fit of calibrate_effects.yaml followed by the time-domain polish: the virtual test of the
# tri-tone records (3 tones each, friction slipping under all three) replaces the describing
# function, so what the multi-tone describing function leaves out (harmonics beyond its lines,
# the records' start-up) cannot bias the fit. The campaign has what makes a polish slow: strong
# friction, a lightly damped rig mode (74.7 Hz, zeta 5e-4) next to the 74 Hz tone (those records
# settle from rest, 26-38 s, as the rig does), and a 2 s record period (gcd of the tones 0.5 Hz).
#   ttfit fit configs/campaigns/tritone_td_locked/calibrate_polish.yaml --out out/tritone_polish
# Measured on 2 cores: linear fit 6 s, polish 28-32 s (40-56 point evaluations; with
# `polish: {steady_state: settle}` 83 s, the same optimum to 5 digits).
description: tritone_td_locked, model with ATF damping and per-speed friction, linear multi-tone fit 3-16 Hz, then the time-domain polish
model: model_effects.yaml
dataset: ../../../datasets/tritone_td_locked.h5
plan: plan.yaml
points: all
bands: [3, 16]
parameters:
  - {path: damper.stiffness, initial: 15 Nm/deg, lower: 8 Nm/deg, upper: 25 Nm/deg, prior: "15 ± 2 Nm/deg"}
  - {path: atf_damping.damping, lower: 0 Nm/rpm, upper: 0.5 Nm/rpm}
tables:
  - {path: damper_fric.torque, lower: 0 Nm, upper: 20 Nm}
objective:
  magnitude_db: 1
  fn: 1000
  zeta: 100
  mode_band: [5, 16]
mode: linear
polish: {mode: time, jacobian: linear, method: surrogate}
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 1, zeta_pct: 5}
