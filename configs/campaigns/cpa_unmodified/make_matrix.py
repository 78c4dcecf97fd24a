#!/usr/bin/env python3
"""Writes matrix.csv, the test matrix of plan.yaml (run from this folder; the committed file is
its output): per speed, single tones across the damper mode (5-35 Hz), dense across the CPA's
tuning order (orders 1.80-2.10 in steps of 0.01; 1.85-2.05 in 0.005 at 600 rpm, as
cpa_pinned_damper) and the context orders 2.4 and 3, in Hz on the 0.05 Hz grid, random phases of
seed 521; the dynamic torque of each speed as in cpa_pinned_damper (pendulum swing <= 0.1 rad).
Build C's matrix (cpa_pinned_straight_spring/make_matrix.py) is write_matrix with its own damper
tones and seed."""
import random

AMPLITUDES = {600: 1, 1200: 3, 1800: 5, 2100: 5}  # Nm
DAMPER_HZ = [5, 8, 10, 11, 11.5, 12, 12.5, 13, 14, 16, 20, 25, 30, 35]
CONTEXT_ORDERS = [2.4, 3.0]


def write_matrix(damper_hz, seed, path="matrix.csv"):
    random.seed(seed)
    rows = []
    for rpm, a in AMPLITUDES.items():
        dense = [round(1.85 + 0.005 * k, 3) for k in range(41)] if rpm == 600 else [round(1.80 + 0.01 * k, 2) for k in range(31)]
        orders_hz = [round(o * rpm / 60, 4) for o in dense + CONTEXT_ORDERS]
        # a damper tone within 0.5 Hz of an order tone is left out (the order tones cover it)
        freqs = sorted(set(orders_hz + [f for f in damper_hz if all(abs(f - g) > 0.5 for g in orders_hz)]))
        assert all(abs(round(f / 0.05) * 0.05 - f) < 1e-9 for f in freqs), rpm
        phases = [random.randrange(360) for _ in freqs]
        rows += [f"{rpm}rpm,{k + 1},{rpm},150,{a},{f:g},{p}" for k, (f, p) in enumerate(zip(freqs, phases))]
    with open(path, "w") as out:
        out.write("point,record,speed_rpm,mean_torque_Nm,amplitude_Nm,f1_Hz,phase1_deg\n" + "\n".join(rows) + "\n")


if __name__ == "__main__":
    write_matrix(DAMPER_HZ, 521)
