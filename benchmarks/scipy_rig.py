#!/usr/bin/env python3
"""The virtual test against an independent scipy simulation of the same rig record.

An engineer without ttfit would write the rig's equations in numpy and integrate them with
scipy's solve_ivp. This script does exactly that for the locked one-stage turbine-damper rigs
(configs/campaigns/one_stage_td_locked, tritone_td_locked): it reads the campaign's truth model
(springs, dampers, structural dampers, tanh friction with a speed table, a PI speed controller),
integrates chosen records with LSODA from the static state, processes them as the lab does
(Welch blocks of fs/df samples, symmetric Hann, TTFRF = sqrt(Gyy/Gxx), phase of H2 = Gyy/Gyx),
and compares the TTFRF at every tone with `ttfit simulate --plan` of the same records (a plan
with those records, written by this script). It then times both:

  - per simulated second: scipy's solve time over the seconds it integrated, against one whole
    `ttfit simulate --plan` of the campaign (4 points, every record; process start included)
    over the seconds the rig would run (records x (settle + record));
  - per record: the same scipy time scaled to one record of the plan (settle + record), against
    `ttfit simulate --plan` of a plan with that one record (process start included).

    /usr/bin/python3 benchmarks/scipy_rig.py [--ttfit build/ttfit] [--quick] [--max-error E]

Exit status 1 when a tone's TTFRF differs by more than --max-error (relative magnitude, and
phase in radians), so the script doubles as a test (ctest `scipy_cross_check`, --quick).
Nothing here is shared with ttfit's code: the equations are written from docs/model_format.md.
"""
import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml
from scipy.integrate import solve_ivp

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

# Units of the values the rig's files use, as factors to SI (docs/model_format.md).
UNITS = {
    "kg m^2": 1.0, "Nm/rad": 1.0, "Nm/deg": 180.0 / math.pi, "Nm s/rad": 1.0,
    "Nm/rpm": 60.0 / (2.0 * math.pi), "rad/s": 1.0, "rpm": 2.0 * math.pi / 60.0, "Nm": 1.0,
    "Hz": 1.0, "s": 1.0,
}


def quantity(text, where):
    """'17 Nm/deg' -> 974.03 (SI)."""
    if isinstance(text, (int, float)):
        return float(text)
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*(.*?)\s*", str(text))
    if not m or m.group(2) not in UNITS:
        raise SystemExit(f"scipy_rig: {where}: cannot read '{text}' (units known: {', '.join(UNITS)})")
    return float(m.group(1)) * UNITS[m.group(2)]


class Rig:
    """The model's equations: angles relative to the mean rotation, speeds, controller integrals."""

    def __init__(self, path):
        with open(path) as f:
            doc = yaml.safe_load(f)
        self.nodes = list(doc["nodes"])
        n = len(self.nodes)
        self.inertia = np.array([quantity(doc["nodes"][k]["inertia"], f"{path}: nodes.{k}") for k in self.nodes])
        idx = {k: i for i, k in enumerate(self.nodes)}
        springs, dampers, frictions, controllers = [], [], [], []
        elements = doc["elements"]
        for name, e in elements.items():
            where = f"{path}: elements.{name}"
            t = e["type"]
            unsupported = {"spring": ("stiffening",), "pi_speed_controller": ("reference",)}.get(t, ())
            for key in unsupported:
                if key in e:
                    raise SystemExit(f"scipy_rig: {where}: '{key}' is not written here")
            if t == "spring":
                a, b = e["between"]
                if isinstance(e["stiffness"], dict):
                    raise SystemExit(f"scipy_rig: {where}: a stiffness table is not written here")
                springs.append((name, idx[a], idx[b], quantity(e["stiffness"], where)))
            elif t == "damper":
                a, b = e["between"]
                dampers.append((idx[a], idx[b], quantity(e["damping"], where)))
            elif t == "structural_damper":  # c = eta k / omega_ref across its spring (eq. 3.3)
                host = elements[e["across"]]
                a, b = host["between"]
                f_ref = quantity(e.get("reference", "70 Hz"), where)
                c = quantity(e["loss_factor"], where) * quantity(host["stiffness"], where) / (2 * math.pi * f_ref)
                dampers.append((idx[a], idx[b], c))
            elif t == "friction":
                a, b = e["between"]
                torque = e["torque"]
                if isinstance(torque, dict):
                    table = torque["table"]
                    knots = ([quantity(s, where) for s in table["speed"]], [quantity(v, where) for v in table["torque"]])
                else:
                    knots = ([0.0], [quantity(torque, where)])
                frictions.append((idx[a], idx[b], knots, quantity(e["slip_speed"], where)))
            elif t == "pi_speed_controller":
                controllers.append((idx[e["node"]], quantity(e["kp"], where), quantity(e["ki"], where)))
            else:
                raise SystemExit(f"scipy_rig: {where}: element type '{t}' is not written here")
        if len(controllers) != 1:
            raise SystemExit(f"scipy_rig: {path}: needs exactly one pi_speed_controller (has {len(controllers)})")
        self.n = n
        self.exc = idx[doc["excitation"]["node"]]
        (self.ctrl, self.kp, self.ki), = controllers
        self.spring_names = [s[0] for s in springs]
        self.k = np.array([s[3] for s in springs])
        # Incidence: an element's torque tau acts -tau on its first node, +tau on its second.
        self.Bs = np.zeros((n, len(springs)))
        for j, (_, a, b, _) in enumerate(springs):
            self.Bs[a, j], self.Bs[b, j] = -1.0, 1.0
        self.C = np.zeros((n, n))  # viscous: forces = -C w
        for a, b, c in dampers:
            self.C[a, a] += c
            self.C[b, b] += c
            self.C[a, b] -= c
            self.C[b, a] -= c
        self.fr_a = np.array([f[0] for f in frictions], dtype=int)
        self.fr_b = np.array([f[1] for f in frictions], dtype=int)
        self.fr_knots = [f[2] for f in frictions]
        self.fr_ws = np.array([f[3] for f in frictions])
        self.sensors = {}
        for name, s in doc["sensors"].items():
            if "torque_of" in s:
                self.sensors[name] = self.spring_names.index(s["torque_of"])

    def static_state(self, speed, mean_torque):
        """Every node at the operating speed, the springs carrying the mean torque to the controller."""
        n = self.n
        Ks = self.Bs @ np.diag(self.k) @ self.Bs.T  # stiffness Laplacian
        f = np.zeros(n)
        f[self.exc] += mean_torque
        f[self.ctrl] -= mean_torque  # the controller's integral absorbs the mean torque
        keep = [i for i in range(n) if i != self.ctrl]  # the controller's node as angle datum
        phi = np.zeros(n)
        phi[keep] = np.linalg.solve(Ks[np.ix_(keep, keep)], f[keep])
        return np.concatenate([phi, np.full(n, speed), [mean_torque / self.ki]])

    def rhs_for(self, speed, mean_torque, amplitude, tones, phases):
        """f(t, y) of one record: y = (phi, w, z), phi = theta - speed * t."""
        n, Bs, k, C, inv_j = self.n, self.Bs, self.k, self.C, 1.0 / self.inertia
        fr_a, fr_b, fr_ws = self.fr_a, self.fr_b, self.fr_ws
        # Friction level at the operating point: F(mean of the ports' mean speeds), linear table.
        fr_f = np.array([np.interp(speed, s, v) for s, v in self.fr_knots])
        w2pi = 2 * math.pi * np.asarray(tones)
        ph = np.asarray(phases)
        exc, ctrl, kp, ki = self.exc, self.ctrl, self.kp, self.ki

        def f(t, y):
            phi, w, z = y[:n], y[n:2 * n], y[2 * n]
            force = Bs @ (k * (Bs.T @ phi)) * -1.0 - C @ w  # Bs.T phi = phi_b - phi_a
            tau_f = fr_f * np.tanh((w[fr_a] - w[fr_b]) / fr_ws)
            np.add.at(force, fr_a, -tau_f)
            np.add.at(force, fr_b, tau_f)
            force[exc] += mean_torque + amplitude * np.sum(np.sin(w2pi * t + ph))
            force[ctrl] += -kp * (w[ctrl] - speed) - ki * z
            dy = np.empty_like(y)
            dy[:n] = w - speed
            dy[n:2 * n] = force * inv_j
            dy[2 * n] = w[ctrl] - speed
            return dy

        return f

    def spring_torque(self, y, name):
        j = self.sensors[name]
        phi = y[:self.n]
        a, b = np.argmax(self.Bs[:, j] < 0), np.argmax(self.Bs[:, j] > 0)
        return self.k[j] * (phi[a] - phi[b])  # tau = k (theta_a - theta_b)


def read_plan(path):
    with open(path) as f:
        p = yaml.safe_load(f)
    s = p["sampling"]
    return {
        "fs": quantity(s["fs"], "fs"), "settle": quantity(s["settle"], "settle"),
        "record": quantity(s["record"], "record"), "df": quantity(p["spectral"]["df"], "df"),
        "overlap": float(p["spectral"]["overlap"]), "window": p["spectral"]["window"],
        "symmetry": p["spectral"].get("symmetry", "symmetric"), "doc": p,
    }


def window(name, symmetry, nb):
    """The plan's window (docs/plan_format.md): MATLAB's hann(N) / flattopwin(N), or periodic."""
    period = nb - 1 if symmetry == "symmetric" else nb
    a = 2 * np.pi * np.arange(nb) / period
    if name in ("hann", "hanning"):
        return 0.5 - 0.5 * np.cos(a)
    if name == "flattop":
        c = (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368)
        return c[0] - c[1] * np.cos(a) + c[2] * np.cos(2 * a) - c[3] * np.cos(3 * a) + c[4] * np.cos(4 * a)
    if name == "uniform":
        return np.ones(nb)
    raise SystemExit(f"scipy_rig: window '{name}' is not written here")


def process(x, y, plan, tones):
    """The lab's processing at the tones: TTFRF = sqrt(Gyy/Gxx), phase of H2 = Gyy/Gyx."""
    fs, df = plan["fs"], plan["df"]
    nb = int(round(fs / df))
    step = int(round(nb * (1 - plan["overlap"])))
    w = window(plan["window"], plan["symmetry"], nb)
    bins = [int(round(f / df)) for f in tones]
    gxx, gyy, gyx = np.zeros(len(bins)), np.zeros(len(bins)), np.zeros(len(bins), complex)
    for s0 in range(0, len(x) - nb + 1, step):
        X = np.fft.rfft(w * x[s0:s0 + nb])[bins]
        Y = np.fft.rfft(w * y[s0:s0 + nb])[bins]
        gxx += np.abs(X) ** 2
        gyy += np.abs(Y) ** 2
        gyx += np.conj(Y) * X
    return np.sqrt(gyy / gxx), np.angle(gyy / gyx)


def scipy_record(rig, plan, point, tones, phases_deg, settle, rtol):
    """(TTFRF, phase) at the tones, solve seconds, simulated seconds. Time 0 is the record's
    start (the tones' phases are those at the record's start): the settle runs from -settle."""
    speed = quantity(point["speed"], "speed")
    tm = quantity(point["mean_torque"], "mean_torque")
    amp = quantity(point["amplitude"], "amplitude")
    f = rig.rhs_for(speed, tm, amp, tones, np.radians(phases_deg))
    y0 = rig.static_state(speed, tm)
    n = rig.n
    # The absolute tolerances ttfit's rule gives (docs/virtual_test.md, Tolerances).
    atol = np.concatenate([np.full(n, 1e-2 * rtol), np.full(n, rtol), [1e-2 * rtol]])
    fs, rec = plan["fs"], plan["record"]
    t_rec = np.arange(int(round(rec * fs))) / fs
    t0 = time.perf_counter()
    sol = solve_ivp(f, (-settle, t_rec[-1]), y0, method="LSODA", rtol=rtol, atol=atol, t_eval=t_rec)
    elapsed = time.perf_counter() - t0
    if not sol.success:
        raise SystemExit(f"scipy_rig: solve_ivp failed: {sol.message}")
    x = rig.spring_torque(sol.y, "T_in")
    yv = rig.spring_torque(sol.y, "T_out")
    h, ph = process(x, yv, plan, tones)
    return h, ph, elapsed, settle + t_rec[-1]


def ttfit_plan(plan, point, records):
    """The campaign's plan with one point and the given explicit records."""
    doc = {k: v for k, v in plan["doc"].items() if k not in ("frequencies", "excitation", "points", "records")}
    doc["name"] = plan["doc"]["name"] + "_scipy_check"
    doc["points"] = [point]
    doc["records"] = [{"tones": [f"{f} Hz" for f in t], "phases": [f"{p} deg" for p in ph]} for t, ph in records]
    return doc


def simulate(ttfit, truth, plan_path, out, tag, options=()):
    """`ttfit simulate TRUTH --plan PLAN --out OUT`: (its stderr, wall seconds, process start included)."""
    t0 = time.perf_counter()
    run = subprocess.run([ttfit, "simulate", truth, "--plan", plan_path, "--out", out, *options],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        raise SystemExit(f"scipy_rig: {tag}: ttfit simulate failed (exit {run.returncode}):\n{run.stderr}")
    return run.stderr, wall


def run_ttfit(ttfit, truth, plan_doc, workdir, tag, steady_state="periodic", extra=()):
    """(dataset rows, wall seconds, settle of the one record from rest or None when it started
    at its periodic state, why the record cannot be compared or None)."""
    plan_path = os.path.join(workdir, f"{tag}.yaml")
    out = os.path.join(workdir, f"{tag}.csv")
    with open(plan_path, "w") as f:
        yaml.safe_dump(plan_doc, f, sort_keys=False)
    stderr, wall = simulate(ttfit, truth, plan_path, out, tag, ("--steady-state", steady_state, *extra))
    m = re.search(r"1 after a settle of ([0-9.eE+-]+) s", stderr)
    if steady_state == "settle":
        if not m:
            raise SystemExit(f"scipy_rig: {tag}: no settle reported by ttfit simulate:\n{stderr}")
        settle = float(m.group(1))
        if settle != plan_doc_settle(plan_doc):  # printed to 3 digits: only the plan's own settle is exact
            return read_csv(out), wall, None, f"the virtual test lengthened the settle to {m.group(1)} s (printed rounded)"
        return read_csv(out), wall, settle, None
    if m:  # not started at the periodic state (a failed search, a tone on a lightly damped mode, ...)
        return read_csv(out), wall, None, stderr.strip().splitlines()[-1].strip()
    return read_csv(out), wall, None, None


def plan_doc_settle(plan_doc):
    return quantity(plan_doc["sampling"]["settle"], "settle")


def read_csv(path):
    rows = []
    with open(path) as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    head = lines[0].strip().split(",")
    for ln in lines[1:]:
        rows.append(dict(zip(head, ln.strip().split(","))))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ttfit", default=os.path.join(ROOT, "build", "ttfit"))
    ap.add_argument("--quick", action="store_true", help="two records, no campaign timing")
    ap.add_argument("--rtol", type=float, default=1e-7, help="LSODA's relative tolerance (1e-7)")
    ap.add_argument("--settle", type=float, default=30.0,
                    help="scipy's settle from the static state where ttfit starts at the periodic state, s "
                         "(30: a tri-tone record with slipping friction still moves by 7e-6 after 12 s)")
    ap.add_argument("--max-error", type=float, default=5e-4,
                    help="largest accepted TTFRF difference per tone (relative magnitude; phase in rad); "
                         "5e-4 at the records' default tolerances, 1e-6 with both at rtol 1e-10")
    ap.add_argument("--ttfit-args", default="", help="more options of ttfit simulate (e.g. '--integrator bdf --rtol 1e-9')")
    args = ap.parse_args()

    # campaign, point index, one record (tones Hz, phases deg), ttfit's start of the record:
    # "periodic" (its periodic state; scipy settles --settle s) or "settle" (from rest, for the
    # settle ttfit reports; scipy the same).
    cases = [
        ("one_stage_td_locked", 3, [10.0], [0.0], "periodic"),  # 2000 rpm, 4 Nm friction, at the damper mode
        ("tritone_td_locked", 3, [10.0, 30.0, 60.0], [12.0, 200.0, 45.0], "periodic"),  # 6 Nm, slipping for all three
        ("tritone_td_locked", 3, [9.5, 31.0, 78.0], [12.0, 200.0, 45.0], "settle"),  # from rest, the plan's 3 s
    ]
    if not args.quick:
        cases += [
            ("one_stage_td_locked", 0, [3.0], [0.0], "periodic"),
            ("one_stage_td_locked", 0, [40.0], [0.0], "periodic"),
            ("tritone_td_locked", 2, [8.5, 27.0, 64.0], [100.0, 5.0, 300.0], "settle"),
            ("tritone_td_locked", 0, [8.0, 22.0, 98.0], [100.0, 5.0, 300.0], "periodic"),
        ]
    worst = 0.0
    skipped = 0
    scipy_time = scipy_seconds = 0.0
    print(f"{'campaign':<22}{'point':>8}{'start':>9}{'tone Hz':>9}{'TTFRF scipy':>14}{'TTFRF ttfit':>14}"
          f"{'rel diff':>11}{'phase diff rad':>16}")
    with tempfile.TemporaryDirectory() as work:
        for c, (campaign, pi, tones, phases, start) in enumerate(cases):
            folder = os.path.join(ROOT, "configs", "campaigns", campaign)
            truth = os.path.join(folder, "truth.yaml")
            rig, plan = Rig(truth), read_plan(os.path.join(folder, "plan.yaml"))
            point = plan["doc"]["points"][pi]
            rows, _, settle, why = run_ttfit(args.ttfit, truth, ttfit_plan(plan, point, [(tones, phases)]), work,
                                             f"case{c}", start, args.ttfit_args.split())
            if why:
                print(f"{campaign:<22}{point['label']:>8}  not compared ({start}): {why}")
                skipped += 1
                continue
            h, ph, el, secs = scipy_record(rig, plan, point, tones, phases, args.settle if settle is None else settle,
                                           args.rtol)
            scipy_time += el
            scipy_seconds += secs
            for f, hs, ps in zip(tones, h, ph):
                row = next((x for x in rows if abs(float(x["frequency_Hz"]) - f) < 1e-9), None)
                if row is None:
                    raise SystemExit(f"scipy_rig: {campaign} {point['label']}: ttfit's dataset has no tone at {f} Hz")
                ht, pt = float(row["ttfrf"]), math.radians(float(row["phase_deg"]))
                rel = abs(hs - ht) / ht
                dph = abs(math.remainder(ps - pt, 2 * math.pi))
                worst = max(worst, rel, dph) if math.isfinite(rel) and math.isfinite(dph) else math.inf
                print(f"{campaign:<22}{point['label']:>8}{start:>9}{f:>9.2f}{hs:>14.8f}{ht:>14.8f}{rel:>11.2e}{dph:>16.2e}")
        if scipy_seconds == 0:
            raise SystemExit("scipy_rig: no case could be compared")
        per_s_scipy = scipy_time / scipy_seconds
        print(f"scipy LSODA (rtol {args.rtol:g}): {scipy_time:.2f} s for {scipy_seconds:.0f} simulated s "
              f"({per_s_scipy * 1e3:.1f} ms per simulated s)")
        if not args.quick:
            folder = os.path.join(ROOT, "configs", "campaigns", "one_stage_td_locked")
            truth = os.path.join(folder, "truth.yaml")
            plan = read_plan(os.path.join(folder, "plan.yaml"))
            out = os.path.join(work, "campaign.csv")
            _, campaign_wall = simulate(args.ttfit, truth, os.path.join(folder, "plan.yaml"), out, "campaign")
            n_records = len({(r["point"], r["record"]) for r in read_csv(out)})
            rig_seconds = n_records * (plan["settle"] + plan["record"])
            per_s_ttfit = campaign_wall / rig_seconds
            print(f"ttfit virtual test of one_stage_td_locked: {campaign_wall:.2f} s for {n_records} records x "
                  f"{plan['settle'] + plan['record']:g} s = {rig_seconds:.0f} rig s ({per_s_ttfit * 1e3:.3f} ms per "
                  f"simulated s, process start included)")
            print(f"ratio per simulated second: {per_s_scipy / per_s_ttfit:.0f}x (goal >= 200x)")
            point = plan["doc"]["points"][3]
            one = ttfit_plan(plan, point, [([10.0], [0.0])])
            _, one_wall, _, _ = run_ttfit(args.ttfit, truth, one, work, "one_record")
            scipy_one = per_s_scipy * (plan["settle"] + plan["record"])
            print(f"one record ({plan['settle'] + plan['record']:g} s of rig time): scipy {scipy_one:.2f} s, "
                  f"ttfit {one_wall:.3f} s (process start included): {scipy_one / one_wall:.0f}x")
    print(f"worst TTFRF difference {worst:.2e} (limit {args.max_error:g})"
          + (f"; {skipped} case(s) not compared" if skipped else ""))
    return 0 if worst <= args.max_error and not skipped else 1


if __name__ == "__main__":
    sys.exit(main())
