"""The climbing wheel's gaits as relative periodic orbits (configs/climbing_wheel_orbit.yaml,
docs/physics/climbing-wheel.md#the-rolling-orbit, postprocess/figures/climbing_orbit.py):

- the page's generated block is the script's rendering of docs/physics/climbing-orbit.json;
- one entry of that file is what the binary computes now: the long run at 7.5 deg rerun
  through `oddsweep run` (the script's study cut to that angle), its mean speed, standard
  error and roll rate equal to the file's (one job's values do not depend on the others');
- the statements the page makes of the table hold on the file's numbers: a stable orbit's
  exact speed s/T is the long run's mean speed within its 95% interval wherever both exist (the
  long run settles onto it); down the level's scan in kappa_a the rolling orbit stays stable
  while its period grows, and it ends above the transients' sustained limit; the gaits at 5
  and 7.5 deg are orbits that do not roll (k = 0), as the long run's nil roll rate says; the
  level's fast gait ends at a fold of its own, in the scan's gap above the slow gait's;
- the branch figure's legend names its markers and its right-hand panels magnify the slow
  gait's fold loop;
- the Lyapunov block (configs/climbing_wheel_lyapunov.yaml, 300 s per angle) is the script's
  rendering of the file's `lyapunov` numbers, and those hold what the page says of them: where
  a stable orbit exists (0, 5, 7.5 deg) the largest nontrivial exponent is negative and equals
  ln |mu| / T of the orbit's largest nontrivial Floquet multiplier within its interval, the
  return map repeats after a whole number of the orbit's periods and the run's mean speed holds
  the orbit's s/T in its interval; at 2.5 deg, where no orbit converged from any seed, the
  exponent is positive beyond its interval and the return map does not repeat (chaos); the
  mean speeds of the 300 s runs and of the 120 s long runs agree within their intervals."""

import json
import math

import h5py
import pytest

from conftest import REPO, figure_script, run_oddsweep

NUMBERS = REPO / "docs/physics/climbing-orbit.json"
DOC = REPO / "docs/physics/climbing-wheel.md"


def numbers() -> dict:
    return json.loads(NUMBERS.read_text())


def test_the_page_block_is_the_rendering_of_the_numbers():
    module, page = figure_script("climbing_orbit"), DOC.read_text()
    assert module.render_table(numbers()) in page
    assert module.render_lyapunov(numbers()) in page


def test_the_long_run_at_7_5_deg_is_what_the_binary_computes_now(tmp_path):
    module, table = figure_script("climbing_orbit"), numbers()
    long = table["long"]
    k = long["angle"].index(7.5)
    study = tmp_path / "climbing_rolling_long.yaml"
    study.write_text(module.long_study([7.5]))
    results = run_oddsweep(study, tmp_path / "long.h5", threads=1)
    with h5py.File(results, "r") as f:
        assert f["status"][...].ravel()[0] == 0  # ok
        values = {name: float(f[name][...].ravel()[0])
                  for name in ("speed", "speed_error", "roll_rate")}
    for name in ("speed", "speed_error", "roll_rate"):
        assert abs(values[name] - long[name][k]) <= 1e-9 * abs(long[name][k]), name


def _orbits(table: dict):
    """Every converged orbit in the file: (angle, rolls, speed, stability)."""
    for seed in table["orbit"] + table["seeds"]:
        for j, angle in enumerate(seed["angle"]):
            if seed["status"][j] == "converged":
                yield angle, seed["rolls"], seed["speed"][j], seed["stability"][j]


def test_a_stable_orbit_has_the_long_runs_mean_speed():
    table = numbers()
    long = table["long"]
    checked = set()
    for angle, _, speed, stability in _orbits(table):
        k = long["angle"].index(angle)
        if stability == "stable":
            assert abs(speed - long["speed"][k]) <= long["interval"][k], angle
            checked.add(angle)
    assert {0.0, 5.0, 7.5} <= checked, checked


def test_the_level_orbit_slows_down_to_the_transients_sustained_limit():
    """Down the level's scan in kappa_a each converged orbit is stable, its period grows and
    the lowest kappa_a that has one lies above the transients' sustained limit's bracket (the
    same rolling start: an orbit the start settles onto is a climb the transients see)."""
    table = numbers()
    scan = table["level_scan"]
    found = [(k, o) for k, o in zip(scan["kappa_a"], scan["orbit"])
             if o["status"][0] == "converged"]
    assert len(found) >= 3
    periods = [o["period"][0] for _, o in sorted(found, key=lambda p: -p[0])]
    assert all(a < b for a, b in zip(periods, periods[1:])), periods
    assert all(o["stability"][0] == "stable" for _, o in found)
    i = table["angles"].index(0.0)
    assert min(k for k, _ in found) >= table["sustained_by_transients"]["bracket_lower"][i]


def test_the_level_branch_folds_where_the_transients_stop_climbing():
    """The level's rolling branch turns at a located fold where its largest nontrivial
    multiplier passes +1 (stable before, unstable after), inside the transients' sustained
    limit's bracket and below the onset from rest (rest and rolling coexist between them)."""
    table = numbers()
    i = table["angles"].index(0.0)
    branch = table["branch"][i]
    folds = [b for b in branch["bifurcations"] if b["kind"] == "fold" and b["located"]]
    assert folds, branch["end"]
    fold = folds[0]["parameter"]
    sustained = table["sustained_by_transients"]
    assert sustained["bracket_lower"][i] <= fold <= sustained["bracket_upper"][i]
    assert fold < table["onset_from_rest"]["value"][i]
    points = branch["points"]
    k = folds[0]["after"]
    assert points["stability"][k - 1] == "stable" and points["largest_nontrivial"][k - 1] < 1
    assert points["stability"][k + 1] == "unstable" and points["largest_nontrivial"][k + 1] > 1
    assert min(points["parameter"]) == pytest.approx(fold, abs=1e-4)


def test_the_level_fast_gait_folds_in_the_gap_of_the_scan():
    """The level's fast gait, continued down from the scan's lowest fast orbit, turns at a
    located fold where a real multiplier passes +1 (stable before, unstable after), between
    the scan's highest kappa_a with no orbit and that start, above the slow gait's fold; the
    gait is faster there than the slow gait anywhere on its branch."""
    table = numbers()
    scan = table["level_scan"]
    fast = [b for b in table["level_branches"] if b["points"]["parameter"][0] == 0.025]
    assert len(fast) == 1
    branch, points = fast[0], fast[0]["points"]
    start = scan["orbit"][scan["kappa_a"].index(0.025)]
    assert start["status"][0] == "converged"
    assert points["speed"][0] == pytest.approx(start["speed"][0], rel=1e-8)
    folds = [b for b in branch["bifurcations"] if b["kind"] == "fold"]
    assert len(folds) == 1 and folds[0]["located"]
    fold, k = folds[0], folds[0]["after"]
    gap = max(kappa for kappa, o in zip(scan["kappa_a"], scan["orbit"])
              if o["status"][0] != "converged" and kappa < 0.025)
    assert gap < fold["parameter"] < 0.025
    assert min(points["parameter"]) == pytest.approx(fold["parameter"], abs=1e-4)
    (before, im_before), (after, im_after) = (fold["multipliers_before"][0],
                                              fold["multipliers_after"][0])
    assert im_before == 0 and im_after == 0 and before < 1 < after
    assert all(s == "stable" for s in points["stability"][:k + 1])
    assert all(s == "unstable" for s in points["stability"][k + 1:])
    slow = table["branch"][table["angles"].index(0.0)]
    slow_fold = min(b["parameter"] for b in slow["bifurcations"] if b["kind"] == "fold")
    assert slow_fold < fold["parameter"]
    assert points["speed"][k] > max(slow["points"]["speed"])


def test_the_configs_branch_from_0_06_reaches_the_fast_gaits_fold():
    """The config's own branch, from the orbit at kappa_a = 0.06, stays stable down to one
    located fold, the fast gait's: the same kappa_a and period as the branch from 0.025 (two
    continuations of one fold, to 1e-9 and 1e-5 s); the fold recorded after the point that
    precedes it, a real multiplier passes +1 between that point (stable) and the next
    (unstable), and the branch's points run out on the unstable side."""
    table = numbers()
    (config,) = [b for b in table["level_branches"] if b["points"]["parameter"][0] == 0.06]
    (fast,) = [b for b in table["level_branches"] if b["points"]["parameter"][0] == 0.025]
    (fold,) = [b for b in config["bifurcations"] if b["kind"] == "fold"]
    (other,) = [b for b in fast["bifurcations"] if b["kind"] == "fold"]
    assert fold["located"]
    assert fold["parameter"] == pytest.approx(other["parameter"], abs=1e-9)
    assert fold["period"] == pytest.approx(other["period"], abs=1e-5)
    points, k = config["points"], fold["after"]
    (before, im_before), (after, im_after) = (fold["multipliers_before"][0],
                                              fold["multipliers_after"][0])
    assert im_before == 0 and im_after == 0 and before < 1 < after
    assert all(s == "stable" for s in points["stability"][:k + 1])
    assert all(s == "unstable" for s in points["stability"][k + 1:])
    assert config["end"] == "max_points reached"


def test_the_gaits_at_5_and_7_5_deg_do_not_roll():
    table = numbers()
    long = table["long"]
    for angle in (5.0, 7.5):
        gaits = [(rolls, stability) for a, rolls, _, stability in _orbits(table) if a == angle]
        assert (0, "stable") in gaits, angle
        k = long["angle"].index(angle)
        assert abs(long["roll_rate"][k]) < 1e-3, angle  # rad/s: no face in 120 s


def test_the_branch_figure_names_its_markers_and_magnifies_the_slow_fold():
    """The legend names every marker the figure draws (the orbits at 0.06, the scan's orbits,
    the folds), and its right-hand panels span the slow gait's fold loop, both folds inside
    them, on a kappa_a range a tenth of the left panel's or less."""
    module, table = figure_script("climbing_orbit"), numbers()
    figures = []
    module.save = lambda fig, out: figures.append(fig)
    module.branch_figure(table, "unused.png")
    (fig,) = figures
    top, zoom = fig.axes[0], fig.axes[1]
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    for wanted in ("orbit at $\\kappa_a$ = 0.06 (10 s transient)",
                   "level: orbit from its own 10 s transient (stable)", "fold"):
        assert wanted in labels, labels
    slow = table["branch"][table["angles"].index(0.0)]
    low, high = zoom.get_xlim()
    assert all(low < b["parameter"] < high for b in slow["bifurcations"])
    assert high - low < 0.1 * (top.get_xlim()[1] - top.get_xlim()[0])
    module.plt.close(fig)


def _lyapunov(table: dict, angle: float) -> dict:
    """The Lyapunov run's numbers at `angle`, one value a key."""
    lyapunov = table["lyapunov"]
    k = lyapunov["angle"].index(angle)
    assert lyapunov["status"][k] == "ok", (angle, lyapunov["reason"][k])
    return {key: value[k] for key, value in lyapunov.items() if isinstance(value, list)}


def test_a_stable_orbits_lyapunov_exponent_is_its_floquet_exponent():
    """On the stable orbits (the level's roll, the gaits in place at 5 and 7.5 deg) the run
    settles onto the orbit: the exponent is negative at 95%, ln |mu| / T lies in its interval,
    the return map, where the section is crossed, is a finite set whose cycle takes a whole
    number of periods (on the level 4 crossings per 3 faces: the section is not invariant under
    the roll), and the mean speed's interval holds the orbit's s/T."""
    module, table = figure_script("climbing_orbit"), numbers()
    stable, cycles = set(), {}
    for i, angle in enumerate(table["angles"]):
        orbit = module.converged_orbit(table, angle)
        if orbit is None or orbit["stability"] != "stable":
            continue
        run = _lyapunov(table, angle)
        floquet = math.log(orbit["largest_nontrivial"]) / orbit["period"]
        assert run["exponent_upper"] < 0, angle
        assert run["exponent_lower"] <= floquet <= run["exponent_upper"], (angle, floquet)
        assert run["speed_lower"] <= orbit["speed"] <= run["speed_upper"], angle
        assert module.verdict(table, i) == ("periodic" if orbit["rolls"] else "stalled")
        stable.add(angle)
        if run["crossings"]:
            assert run["return_recurrence"] is not None, angle
            periods = run["return_cycle"] / orbit["period"]
            assert abs(periods - round(periods)) < 1e-3, (angle, periods)
            cycles[angle] = (run["return_recurrence"], round(periods))
    assert stable == {0.0, 5.0, 7.5}, stable
    assert cycles[0.0] == (4, 3), cycles


def test_at_2_5_deg_the_gait_is_chaotic():
    """No orbit converged at 2.5 deg from any seed; the exponent is positive beyond its
    interval (nearby gaits separate) and the return times do not repeat."""
    module, table = figure_script("climbing_orbit"), numbers()
    assert module.converged_orbit(table, 2.5) is None
    run = _lyapunov(table, 2.5)
    assert run["exponent_lower"] > 0
    assert run["return_recurrence"] is None
    assert module.verdict(table, table["angles"].index(2.5)) == "chaotic"


def test_the_mean_speeds_of_the_two_long_runs_agree():
    """The 300 s run after a 20 s transient and the 120 s long run after 10 s, from the same
    rolling start: their mean speeds differ by less than the sum of their 95% intervals, at
    every angle (the chaotic one included)."""
    table = numbers()
    long = table["long"]
    for angle in table["angles"]:
        run, k = _lyapunov(table, angle), long["angle"].index(angle)
        half = (run["speed_upper"] - run["speed_lower"]) / 2
        assert abs(run["speed"] - long["speed"][k]) <= half + long["interval"][k], angle
