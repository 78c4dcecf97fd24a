#!/usr/bin/env python3
"""Writes matrix.csv, the test matrix of plan.yaml (run from this folder; the committed file is
its output): per speed, single tones at orders 1.85-2.05 in steps of 0.005 and the context
orders 1.5, 1.75, 2.2, 2.5, in Hz on the 0.05 Hz grid, random phases of seed 520, the same at
every dynamic torque of a speed."""
import random

random.seed(520)
AMPLITUDES = {1200: [0.75, 1.5, 3], 1800: [1.25, 2.5, 5]}  # Nm: pendulum swing <= 0.1 rad at the notch
CONTEXT = [1.5, 1.75, 2.2, 2.5]
rows = []
for rpm, amplitudes in AMPLITUDES.items():
    dense = [round(1.85 + 0.005 * k, 3) for k in range(41)]
    freqs = [round(o * rpm / 60, 4) for o in sorted(set(CONTEXT + dense))]
    assert all(abs(round(f / 0.05) * 0.05 - f) < 1e-9 for f in freqs), rpm
    phases = [random.randrange(360) for _ in freqs]
    for a in amplitudes:
        rows += [f"{rpm}rpm_{a:g}Nm,{k + 1},{rpm},150,{a:g},{f:g},{p}" for k, (f, p) in enumerate(zip(freqs, phases))]
with open("matrix.csv", "w") as out:
    out.write("point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg\n" + "\n".join(rows) + "\n")
