"""The climbing odd wheel end to end through `oddsweep run`, h5py and its figure script
(configs/climbing_*.yaml; docs/physics/climbing-wheel.md).

- The terrain study at the paper's 5 deg: the run succeeds, the wheel cycles clockwise
  (kappa_a > 0) but does not reach the first crest (0.40 m along the incline), the energy
  balance closes, and the figure is drawn from the recorded centre and phase.
- A threshold search cut from configs/climbing_wheel.yaml: the threshold found on the level
  is drawn, the one not found at 5 deg is NaN and not drawn.
- The page's generated tables: docs/physics/climbing-wheel.md's block is the script's
  rendering of docs/physics/climbing-wheel.json, entries of that file are what the binary
  computes now (one job of each study rerun: values equal), and the statements the page makes
  of the tables hold on them."""

import json
import re
import subprocess

import h5py
import numpy as np
import pytest

from conftest import REPO, figure_script, oddsweep_binary, run_config

NUMBERS = REPO / "docs/physics/climbing-wheel.json"
DOC = REPO / "docs/physics/climbing-wheel.md"


def cut_study(config: str, replacements, tmp_path):
    text = (REPO / "configs" / config).read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    study = tmp_path / config
    study.write_text(text)
    return study


def run_study(study, results, expected=0):
    run = subprocess.run([str(oddsweep_binary()), "run", str(study), "-o", str(results),
                          "--quiet", "--threads", "1"], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == expected, run.stderr
    return run


def test_the_terrain_at_five_degrees_is_not_crossed_and_is_drawn(tmp_path_factory, tmp_path):
    results = run_config(tmp_path_factory, "climbing_terrain")
    with h5py.File(results, "r") as f:
        assert (f["status"][...] == 0).all()
        centre = f["series/job_0/centre"][...]
        phase = f["series/job_0/phase"][...]
        assert f["rotation_sense"][0] == -1
        assert abs(f["energy_residual"][0]) < 1e-6 * f["motor_work"][0]
    uphill = np.array([np.cos(np.radians(5)), np.sin(np.radians(5))])
    assert (centre @ uphill).max() < 0.4
    assert centre[-1] @ uphill < 0
    assert np.all(np.abs(phase) <= np.pi)
    run = subprocess.run(["/usr/bin/python3", str(REPO / "postprocess/figures/climbing_wheel.py"),
                          str(results), "-o", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "climbing_terrain_trajectory.png").stat().st_size > 10_000
    assert "rotation sense -1" in run.stdout


def test_a_threshold_not_found_is_not_drawn(tmp_path):
    # configs/climbing_wheel.yaml at 0 and 5 deg, shortened (12 s runs, 6 s window) and with a
    # coarse search: the level's onset from rest is found, 5 deg is not climbed at any
    # kappa_a of the bracket (docs/physics/climbing-wheel.md#results).
    study = cut_study("climbing_wheel.yaml", (
        ("  profile_angle: [0, 2.5, 5, 7.5]", "  profile_angle: [0, 5]"),
        ("  kappa_a: [-0.1, 0, 0.04, 0.06, 0.08, 0.1, 0.12]", "  kappa_a: [0.1]"),
        ("  window: 20 ", "  window: 6 "),
        ("  t_end: 30 ", "  t_end: 12 "),
        ("  jobs: [12, 19]", "  jobs: [0]"),
        ("  xtol: 2.0e-3", "  xtol: 1.0e-2"),
        ("  max_evaluations: 12", "  max_evaluations: 7")), tmp_path)
    results = tmp_path / "cut.h5"
    run = run_study(study, results, expected=6)
    assert "profile_angle = 5: no sign change" in run.stderr
    with h5py.File(results, "r") as f:
        assert f["threshold/found"][...].tolist() == [1, 0]
        assert np.isnan(f["threshold/value"][1]) and np.isnan(f["threshold/bracket_lower"][1])
        lower, value, upper = (f[f"threshold/{name}"][0]
                               for name in ("bracket_lower", "value", "bracket_upper"))
    assert 0.04 <= lower <= value <= upper <= 0.12
    draw = subprocess.run(["/usr/bin/python3", str(REPO / "postprocess/figures/climbing_wheel.py"),
                           str(results), "-o", str(tmp_path)], capture_output=True, text=True,
                          timeout=120)
    assert draw.returncode == 0, draw.stderr
    assert draw.stdout.count("climbing threshold at") == 1


def test_the_page_shows_the_generated_tables():
    numbers = json.loads(NUMBERS.read_text())
    block = figure_script("climbing_wheel").render_tables(numbers)
    assert block in DOC.read_text(), (
        "docs/physics/climbing-wheel.md's tables are not those of climbing-wheel.json: "
        "regenerate them with `postprocess/figures/climbing_wheel.py - --doc "
        "docs/physics/climbing-wheel.md --table docs/physics/climbing-wheel.json`")


ANGLES = "  profile_angle: [0, 2.5, 5, 7.5]"
KAPPAS = "  kappa_a: [-0.1, 0, 0.04, 0.06, 0.08, 0.1, 0.12]"


@pytest.mark.parametrize("config, key, replacements, index", [
    # from rest, 2.5 deg, kappa_a = 0.1
    ("climbing_wheel.yaml", "rest",
     ((ANGLES, "  profile_angle: [2.5]"), (KAPPAS, "  kappa_a: [0.1]")), (1, 5)),
    # started rolling, 0 deg, kappa_a = 0.04 (below the onset from rest)
    ("climbing_rolling.yaml", "rolling",
     ((ANGLES, "  profile_angle: [0]"), (KAPPAS, "  kappa_a: [0.04]")), (0, 2)),
    # the band: c_c = 3 N s/m, mu = 1, kappa_a = 0.1
    ("climbing_band.yaml", "band",
     (("  contact_damping: [1, 3, 10, 30]", "  contact_damping: [3]"),
      ("  friction: [0.5, 1, 1.5]", "  friction: [1]"),
      ("  kappa_a: [0.06, 0.1, 0.15]", "  kappa_a: [0.1]")), (1, 1, 1)),
])
def test_the_tables_are_what_the_model_computes(tmp_path, config, key, replacements, index):
    # One job of the study, without its threshold search and recorded series.
    study = cut_study(config, replacements, tmp_path)
    text = study.read_text()
    text = re.sub(r"\nthreshold:\n(  .*\n)+", "\n", text)
    text = re.sub(r"\nrecord:\n(  .*\n)+", "\n", text)
    study.write_text(text)
    results = tmp_path / "one.h5"
    run_study(study, results)
    table = json.loads(NUMBERS.read_text())[key]
    expected = table["speed"], table["speed_error"]
    for name, values in zip(("speed", "speed_error"), expected):
        for i in index:
            values = values[i]
        with h5py.File(results, "r") as f:
            computed = float(np.ravel(f[name][...])[0])
        assert computed == pytest.approx(values, rel=1e-9, abs=1e-12), name


def test_the_page_says_what_the_tables_show():
    numbers = json.loads(NUMBERS.read_text())
    rest, rolling, band = numbers["rest"], numbers["rolling"], numbers["band"]
    onset, sustained = rest["threshold"]["value"], rolling["threshold"]["value"]
    angles = rest["profile_angle"]
    level, shallow, paper = angles.index(0.0), angles.index(2.5), angles.index(5.0)
    # Once rolling it keeps climbing below the onset from rest, on the level and at 2.5 deg.
    for i in (level, shallow):
        assert onset[i] is not None and sustained[i] is not None
        assert sustained[i] < onset[i]
    # At 5 deg and the default contact it does not climb from rest, and started rolling only
    # at the top of the range; at 7.5 deg from neither start.
    steep = angles.index(7.5)
    assert onset[paper] is None and max(rest["speed"][paper]) < 0.005
    assert sustained[paper] is not None and sustained[paper] > 0.1
    assert onset[steep] is None and sustained[steep] is None
    # Over the band the contact damping decides: dead contacts go down at every mu for
    # kappa_a >= 0.1, bouncy ones climb at most of those points.
    strong = [k for k, value in enumerate(band["kappa_a"]) if value >= 0.1]
    speed = np.array(band["speed"])
    dead = [i for i, c in enumerate(band["contact_damping"]) if c >= 10]
    bouncy = [i for i, c in enumerate(band["contact_damping"]) if c <= 3]
    assert (speed[np.ix_(dead, range(len(band["friction"])), strong)] < 0).all()
    climbs = speed[np.ix_(bouncy, range(len(band["friction"])), strong)] > 0.005
    assert climbs.mean() > 0.5
