"""The climbing wheel's rolling orbits (configs/climbing_wheel_orbit.yaml,
docs/physics/climbing-wheel.md#the-rolling-orbit, postprocess/figures/climbing_orbit.py):

- the page's generated block is the script's rendering of docs/physics/climbing-orbit.json;
- one entry of that file is what the binary computes now: the level orbit at kappa_a = 0.06
  rerun through `oddsweep run` (the config cut to that angle, no branch), its speed s/T and
  period equal to the file's to the Newton tolerance;
- the statements the page makes of the table hold on the file's numbers: where the rolling
  branch has a fold and the wheel an onset from rest, the fold lies below the onset (rest and
  rolling coexist between them)."""

import importlib.util
import json
import sys

import h5py

from conftest import REPO, run_oddsweep

NUMBERS = REPO / "docs/physics/climbing-orbit.json"
DOC = REPO / "docs/physics/climbing-wheel.md"


def figure_module():
    """postprocess/figures/climbing_orbit.py as a module (its folder on sys.path, as when it
    is run as a file)."""
    sys.path.insert(0, str(REPO / "postprocess/figures"))
    spec = importlib.util.spec_from_file_location(
        "climbing_orbit_figure", REPO / "postprocess/figures/climbing_orbit.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_block_is_the_rendering_of_the_numbers():
    module = figure_module()
    numbers = json.loads(NUMBERS.read_text())
    assert module.render_table(numbers) in DOC.read_text()


def test_the_level_orbit_is_what_the_binary_computes_now(tmp_path):
    numbers = json.loads(NUMBERS.read_text())
    i = numbers["profile_angle"].index(0.0)
    assert numbers["orbit"]["status"][i] == "converged"
    text = (REPO / "configs/climbing_wheel_orbit.yaml").read_text()
    text = text[:text.index("  continuation:")] + text[text.index("output:"):]
    old = "profile_angle: [0, 2.5, 5, 7.5]"
    assert old in text
    study = tmp_path / "level_orbit.yaml"
    study.write_text(text.replace(old, "profile_angle: [0]"))
    results = run_oddsweep(study, tmp_path / "level_orbit.h5", threads=1)
    with h5py.File(results, "r") as f:
        assert f["orbit/status"][0] == b"converged"
        period = float(f["orbit/period"][0])
        speed = float(f["orbit/shift_along"][0]) / period
        assert f["orbit"].attrs["rolls"] == 1
    assert abs(period - numbers["orbit"]["period"][i]) < 1e-6 * period
    assert abs(speed - numbers["orbit"]["speed"][i]) < 1e-6 * speed


def test_a_fold_lies_below_the_onset_from_rest():
    numbers = json.loads(NUMBERS.read_text())
    onsets = numbers["onset_from_rest"]["value"]
    checked = 0
    for i, folds in enumerate(numbers["branch"]["folds"]):
        located = [f["kappa_a"] for f in folds if f["located"]]
        if located and onsets[i] is not None:
            assert min(located) < onsets[i]
            checked += 1
    assert checked > 0
