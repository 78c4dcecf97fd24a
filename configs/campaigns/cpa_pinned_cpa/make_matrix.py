#!/usr/bin/env python3
"""Writes matrix.csv, the test matrix of plan.yaml (run from this folder; the committed file is
its output): per speed, single tones across the damper mode and the rig modes above it (5-60
Hz, on the 0.05 Hz grid), random phases of seed 523; 3 Nm at 1200 rpm, 5 Nm at 2100 rpm."""
import random

random.seed(523)
AMPLITUDES = {1200: 3, 2100: 5}  # Nm
FREQS = [5, 6, 7, 8, 9, 10, 10.5, 11, 11.5, 12, 12.5, 13, 13.5, 14, 15, 16, 18, 20, 25, 30, 35, 40, 50, 60]
rows = []
for rpm, a in AMPLITUDES.items():
    phases = [random.randrange(360) for _ in FREQS]
    rows += [f"{rpm}rpm,{k + 1},{rpm},150,{a},{f:g},{p}" for k, (f, p) in enumerate(zip(FREQS, phases))]
with open("matrix.csv", "w") as out:
    out.write("point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg\n" + "\n".join(rows) + "\n")
