"""The Python module against the CLI it mirrors: the same numbers (FRF, modes, simulation,
fit, tuning), the same one-line errors (as ValueError / RuntimeError), datasets that round-trip,
progress callbacks, and Ctrl-C during a long fit as KeyboardInterrupt. Run by ctest
(tests/CMakeLists.txt) with PYTHONPATH at the built module."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

import ttfit

SRC = os.environ["TTFIT_SOURCE_DIR"]
BIN = os.environ["TTFIT_BINARY"]
MODELS = os.path.join(SRC, "configs", "models")
CAMPAIGN = os.path.join(SRC, "configs", "campaigns", "one_stage_td_locked")


def cli(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def test_frf_equals_the_cli_for_a_linear_and_a_describing_function_model(tmp_path):
    freqs = [1.0, 2.5, 7.3, 10.0, 12.2, 19.0, 33.3, 48.0]
    cases = [
        (os.path.join(MODELS, "ptva_sun.yaml"), {}),
        (os.path.join(CAMPAIGN, "truth.yaml"), {"speed": 1500.0, "mean_torque": 100.0, "amplitude": 20.0}),
    ]
    for path, op in cases:
        out = tmp_path / "frf.csv"
        args = ["frf", path, "--freqs", ",".join(repr(f) for f in freqs), "--out", str(out)]
        if op:
            args += ["--speed", repr(op["speed"]), "--mean-torque", repr(op["mean_torque"]), "--amplitude", repr(op["amplitude"])]
        r = cli(*args)
        assert r.returncode == 0, r.stderr
        _, rows = read_csv(out)
        m = ttfit.Model.load(path)
        h = m.frf(freqs, **op)
        assert isinstance(h["magnitude"], np.ndarray)
        np.testing.assert_allclose(h["frequency_Hz"], [r[0] for r in rows], rtol=0, atol=0)
        np.testing.assert_allclose(h["magnitude"], [r[1] for r in rows], rtol=1e-12)
        np.testing.assert_allclose(h["phase_deg"], [r[2] for r in rows], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(np.abs(h["value"]), h["magnitude"], rtol=1e-12)


def test_modes_equal_the_cli(tmp_path):
    path = os.path.join(MODELS, "dyno_2dof.yaml")
    r = cli("modes", path, "--out", str(tmp_path / "modes.json"))
    assert r.returncode == 0, r.stderr
    want = json.load(open(tmp_path / "modes.json"))
    got = ttfit.Model.load(path).modes()
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g["kind"] == w["kind"]
        assert g["fn_Hz"] == pytest.approx(w["fn_Hz"], rel=1e-12, abs=1e-12)
        assert g["zeta"] == pytest.approx(w["zeta"], rel=1e-12, abs=1e-12)


def test_parameters_by_path_in_the_users_units():
    m = ttfit.Model.load(os.path.join(MODELS, "ptva_sun.yaml"))
    assert "rubber.stiffness" in m.parameters
    assert m.unit("rubber.stiffness") == "Nm/rad"
    assert m.get("rubber.stiffness") == pytest.approx(47.39, rel=1e-15)
    assert m.get("rubber.stiffness", unit="Nm/deg") == pytest.approx(47.39 * math.pi / 180, rel=1e-14)
    m.set("rubber.stiffness", 1.0, unit="Nm/deg")
    assert m.get("rubber.stiffness") == pytest.approx(180 / math.pi, rel=1e-14)
    # the FRF follows the new value: the absorber's notch moves
    f = np.linspace(2, 40, 400)
    before = ttfit.Model.load(os.path.join(MODELS, "ptva_sun.yaml")).frf(f)["magnitude"]
    assert not np.allclose(before, m.frf(f)["magnitude"])
    # the text with the new value loads back with it
    again = ttfit.Model.from_yaml(m.yaml(), os.path.join(MODELS, "written.yaml"))
    assert again.get("rubber.stiffness") == pytest.approx(180 / math.pi, rel=1e-15)


def test_errors_are_the_clis_one_line_messages(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = open(os.path.join(MODELS, "ptva_sun.yaml")).read().replace("stiffness: 47.39 Nm/rad", "stiffness: -47.39 Nm/rad")
    bad.write_text(text)
    r = cli("frf", str(bad))
    assert r.returncode == 2
    prefix = "ttfit frf: error: "
    assert r.stderr.startswith(prefix)
    with pytest.raises(ValueError) as e:
        ttfit.Model.load(str(bad))
    assert str(e.value) == r.stderr[len(prefix):].rstrip("\n")
    m = ttfit.Model.load(os.path.join(MODELS, "ptva_sun.yaml"))
    with pytest.raises(ValueError, match="rubber.stifness"):
        m.get("rubber.stifness")
    with pytest.raises(ValueError, match="frequencies must be finite and > 0 Hz"):
        m.frf([1.0, -2.0])
    with pytest.raises(ValueError):
        m.set("rubber.stiffness", 1.0, unit="Nm")
    with pytest.raises(ValueError):
        m.set("rubber.stiffness", -1.0)
    with pytest.raises(ValueError):
        ttfit.fit(str(tmp_path / "missing.yaml"))


def test_simulation_equals_the_cli(tmp_path):
    path = os.path.join(MODELS, "msl_first.yaml")
    out = tmp_path / "sim.csv"
    r = cli("simulate", path, "--duration", "0.2", "--interval", "0.001", "--out", str(out))
    assert r.returncode == 0, r.stderr
    header, rows = read_csv(out)
    got = ttfit.Model.load(path).simulate(0.2, interval=0.001)
    np.testing.assert_allclose(got["time"], [r[0] for r in rows], rtol=0, atol=1e-15)
    for j, name in enumerate(header[1:], start=1):
        np.testing.assert_allclose(got[name], [r[j] for r in rows], rtol=1e-12, atol=1e-15)


def test_datasets_round_trip_in_every_writable_format(tmp_path):
    ds = ttfit.Dataset.read(os.path.join(SRC, "datasets", "one_stage_td_locked.h5"))
    assert len(ds) == len(ds.points) > 0
    for ext, binary in (("h5", False), ("csv", False), ("uff", False), ("uff", True)):
        path = str(tmp_path / ("copy." + ext))
        ds.write(path, uff_binary=binary)
        back = ttfit.read_dataset(path)
        assert back.hardware == ds.hardware
        assert len(back.points) == len(ds.points)
        for a, b in zip(ds.points, back.points):
            for key in ("id", "speed_rpm", "mean_torque_Nm", "dynamic_torque_Nm", "clutch", "label", "input_speed_rpm", "speed_ratio"):
                assert a[key] == b[key], (ext, key)
            # a complex FRF holds the phase modulo 360 degrees
            np.testing.assert_allclose(np.remainder(a["phase_deg"] - b["phase_deg"] + 180, 360) - 180, 0, atol=1e-9)
            for key in ("frequency_Hz", "ttfrf", "coherence", "speed_frf"):
                if a[key] is None:
                    assert b[key] is None
                else:
                    np.testing.assert_allclose(a[key], b[key], rtol=1e-11 if ext == "uff" else 0, atol=0)
    with pytest.raises(KeyError):
        ds.point("no_such_point")


def test_virtual_test_of_a_linear_model_measures_its_frf():
    m = ttfit.Model.load(os.path.join(MODELS, "ptva_sun.yaml"))
    ds = m.virtual_test(os.path.join(SRC, "configs", "tune", "plans", "ptva_sun.yaml"))
    p = ds.points[0]
    np.testing.assert_allclose(p["ttfrf"], m.frf(p["frequency_Hz"])["magnitude"], rtol=1e-5)


def test_joint_fit_equals_ttfit_fit_and_diagnose_refuses_it(tmp_path):
    calib = os.path.join(SRC, "configs", "campaigns", "cpa_study_joint", "calibrate.yaml")
    r = cli("fit", calib, "--out", str(tmp_path / "cli"), "--quiet")
    assert r.returncode == 0, r.stderr
    want = json.load(open(tmp_path / "cli" / "fit.json"))
    got = ttfit.fit(calib, out=str(tmp_path / "py"), quiet=True)
    assert [b["name"] for b in got["builds"]] == [b["name"] for b in want["builds"]]
    assert "straight_spring.stiffness@pinned_cpa" in got["parameters"]
    for name, p in want["parameters"].items():
        assert got["parameters"][name]["value"] == pytest.approx(p["value"], rel=1e-9), name
    assert os.path.exists(tmp_path / "py" / "builds" / "pinned_cpa" / "fitted_model.yaml")
    with pytest.raises(ValueError, match="ttfit.diagnose takes a CALIB of one model and one dataset"):
        ttfit.diagnose(calib)


def test_fit_equals_ttfit_fit_and_reports_progress(tmp_path):
    calib = os.path.join(CAMPAIGN, "calibrate.yaml")
    r = cli("fit", calib, "--out", str(tmp_path / "cli"), "--quiet")
    assert r.returncode == 0, r.stderr
    want = json.load(open(tmp_path / "cli" / "fit.json"))
    lines = []
    got = ttfit.fit(calib, out=str(tmp_path / "py"), progress=lines.append)
    assert lines and all(isinstance(s, str) for s in lines)
    assert got["converged"] == want["converged"]
    assert set(got["parameters"]) == set(want["parameters"])
    for name, p in want["parameters"].items():
        assert got["parameters"][name]["value"] == pytest.approx(p["value"], rel=1e-9), name
    assert got["cost"] == pytest.approx(want["cost"], rel=1e-9)
    assert json.load(open(tmp_path / "py" / "fit.json"))["cost"] == got["cost"]
    # an exception in the progress callback stops the fit and arrives as itself
    def boom(line):
        raise ZeroDivisionError("from the callback")
    with pytest.raises(ZeroDivisionError, match="from the callback"):
        ttfit.fit(calib, progress=boom)


def test_tune_equals_ttfit_tune(tmp_path):
    tune = os.path.join(SRC, "configs", "tune", "tva_den_hartog.yaml")
    r = cli("tune", tune, "--out", str(tmp_path / "cli"), "--quiet")
    assert r.returncode == 0, r.stderr
    want = json.load(open(tmp_path / "cli" / "tune.json"))
    got = ttfit.tune(tune)
    assert got["tuned_db"] == want["tuned_db"]
    assert [p["tuned_si"] for p in got["parameters"]] == [p["tuned_si"] for p in want["parameters"]]


def test_ctrl_c_during_a_long_fit_raises_keyboard_interrupt():
    # the fit (linear stage and time-domain polish) takes several seconds; the signal arrives at
    # its first progress line and the call must end soon after, not when the fit would have
    script = (
        "import sys, time, ttfit\n"
        "t0 = time.monotonic()\n"
        "def progress(line):\n"
        "    print('progress', flush=True)\n"
        "try:\n"
        f"    ttfit.fit({os.path.join(CAMPAIGN, 'calibrate_effects.yaml')!r}, progress=progress)\n"
        "    print('finished', flush=True)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted %.2f' % (time.monotonic() - t0), flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    assert p.stdout.readline().strip() == "progress"
    t_signal = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    waited = time.monotonic() - t_signal
    last = [l for l in out.splitlines() if l != "progress"]
    assert last and last[-1].startswith("interrupted"), out
    assert p.returncode == 0
    assert waited < 4.0, f"the fit went on for {waited:.1f} s after the signal"  # it would run several more


def test_diagnose_reports_progress_and_returns_diagnosis_json():
    lines = []
    d = ttfit.diagnose(os.path.join(CAMPAIGN, "calibrate.yaml"), progress=lines.append)
    assert lines
    assert "rounds" in d and d["rounds"], d.keys()
    names = [c["effect"] for c in d["rounds"][0]["candidates"]]
    assert names, d["rounds"][0].keys()


def test_bad_frequency_input_is_a_value_error():
    m = ttfit.Model.load(os.path.join(MODELS, "ptva_sun.yaml"))
    with pytest.raises(ValueError, match="expected a sequence of numbers"):
        m.frf(["a", "b"])


def test_the_readmes_example_prints_what_the_readme_says(tmp_path):
    # the README's Python example, run as written from the project root (its output folder
    # moved to tmp_path), prints the README's lines; the matplotlib line depends on the machine
    with open(os.path.join(SRC, "README.md")) as f:
        lines = f.read().split("\n")
    start = lines.index("    /usr/bin/python3 - <<'PY'") + 1
    end = lines.index("    PY", start)
    script = "\n".join(l[4:] for l in lines[start:end]).replace('"fit_py', '"' + str(tmp_path / "fit_py"))
    said = lines.index("prints (here, without matplotlib; with it, fit_py/750rpm.png shows test against model)") + 2
    want = []
    while lines[said].startswith("    "):
        want.append(lines[said][4:])
        said += 1
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    got = subprocess.run([sys.executable, "-c", script], cwd=SRC, capture_output=True, text=True, env=env)
    assert got.returncode == 0, got.stderr
    printed = got.stdout.rstrip("\n").split("\n")
    assert printed[:2] == want[:2]
    try:
        import matplotlib  # noqa: F401
        assert len(printed) == 2 and os.path.exists(tmp_path / "fit_py" / "750rpm.png")
    except ImportError:
        assert printed[2:] == ["no matplotlib: no plot"]


def test_compare_equals_the_cli_in_its_three_forms(tmp_path):
    calib = os.path.join(CAMPAIGN, "calibrate.yaml")
    truth = os.path.join(CAMPAIGN, "truth.yaml")
    model = os.path.join(CAMPAIGN, "baseline.yaml")
    data = os.path.join(SRC, "datasets", "one_stage_td_locked.h5")
    for i, (args, kwargs) in enumerate((([calib], {}), ([calib, "--model", truth], {"model": truth}), ([model, data], {"dataset": data}))):
        out = tmp_path / f"cli{i}"
        r = cli("compare", *args, "--out", str(out), "--quiet")
        assert r.returncode == 0, r.stderr
        with open(out / "compare.json") as f:
            want = json.load(f)
        got = ttfit.compare(args[0], out=str(tmp_path / f"py{i}"), **kwargs)
        assert got == want
        with open(tmp_path / f"py{i}" / "compare.json") as f:
            assert json.load(f) == want
    with pytest.raises(ValueError) as e:
        ttfit.compare(calib, dataset=data, model=truth)
    assert str(e.value) == "--model: give either CALIB.yaml --model MODEL.yaml or MODEL.yaml DATA.h5, not both"
