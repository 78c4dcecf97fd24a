# Calibration of the nominal (baseline) model of the locked one-stage turbine damper against the
# shipped tri-tone virtual-test campaign (docs/calibration_format.md, "Results"); `plan:` gives
# the linear evaluator the records, so the three tones of each are linearised together.
#   ttfit fit configs/campaigns/tritone_td_locked/calibrate.yaml --out out/tritone_td_locked
# Free: damper stiffness (prior: the manufacturer's 15 +- 2 Nm/deg tolerance band, Table 3.9),
# the friction-vs-speed table and the damper loss factor. The baseline table has knots at
# 0/1000/2000/3000 rpm but the data are at 750/1250/1500/2000 rpm: the 3000 rpm knot has no
# operating point between its neighbours (2000 rpm is its lower neighbour), so it is held at
# the model's value (fixed_knots); 0, 1000 and 2000 rpm are fitted (0 rpm through the 750 rpm
# point, which interpolates 0 and 1000 rpm). To fit knots at the test speeds, re-knot the model
# (model_effects.yaml does).
description: tritone_td_locked, baseline model, linear multi-tone fit 3-16 Hz
model: baseline.yaml
dataset: ../../../datasets/tritone_td_locked.h5
plan: plan.yaml                      # the dataset's own test plan (used by mode: time)
points: all
bands: [3, 16]                       # around the damper mode (~9-12 Hz)
parameters:
  - {path: damper.stiffness, initial: 15 Nm/deg, lower: 8 Nm/deg, upper: 25 Nm/deg, prior: "15 ± 2 Nm/deg"}
  - {path: damper_loss.loss_factor, lower: 0.01, upper: 1.5, scale: log}
tables:
  - {path: damper_fric.torque, lower: 0 Nm, upper: 20 Nm, fixed_knots: [3000 rpm]}
objective:
  magnitude_db: 1                    # per tone, x sqrt(coherence)
  fn: 1000                           # (fn_model/fn_test - 1): 1 % weighs like 1 dB on one tone
  zeta: 100                          # 10 % weighs like 1 dB on one tone
  mode_band: [5, 16]
mode: linear
solver: {multistart: 3, seed: 1, threads: 2}
targets: {fn_pct: 10, zeta_pct: 20}  # the dissertation's acceptance (Table 3.4)
