#!/usr/bin/env python3
"""Writes matrix.csv, the test matrix of plan.yaml (run from this folder; the committed file is
its output): per speed, single tones at orders 1.80-2.10 in steps of 0.01 (1.85-2.05 in 0.005
at 600 rpm) and the context orders, in Hz on the 0.05 Hz grid, random phases of seed 519; the
dynamic torque of each speed as plan.yaml says why."""
import random

random.seed(519)
AMPLITUDES = {600: 1, 1200: 3, 1800: 5, 2100: 5}  # Nm: pendulum swing <= 0.1 rad at the notch
CONTEXT = [1.0, 1.25, 1.5, 1.65, 1.75, 2.2, 2.4, 2.7, 3.0]
rows = []
for rpm, a in AMPLITUDES.items():
    dense = [round(1.85 + 0.005 * k, 3) for k in range(41)] if rpm == 600 else [round(1.80 + 0.01 * k, 2) for k in range(31)]
    freqs = [round(o * rpm / 60, 4) for o in sorted(set(CONTEXT + dense))]
    assert all(abs(round(f / 0.05) * 0.05 - f) < 1e-9 for f in freqs), rpm
    phases = [random.randrange(360) for _ in freqs]
    rows += [f"{rpm}rpm,{k + 1},{rpm},150,{a},{f:g},{p}" for k, (f, p) in enumerate(zip(freqs, phases))]
with open("matrix.csv", "w") as out:
    out.write("point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg\n" + "\n".join(rows) + "\n")
