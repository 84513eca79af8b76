"""The climbing odd wheel's gaits as relative periodic orbits: the per-angle table of
docs/physics/climbing-wheel.md#the-rolling-orbit and the rolling branch's figure
(configs/climbing_wheel_orbit.yaml).

Usage::

    /usr/bin/python3 postprocess/figures/climbing_orbit.py --run results/climbing_orbit \
        --table docs/physics/climbing-orbit.json -o results/
    /usr/bin/python3 postprocess/figures/climbing_orbit.py \
        --doc docs/physics/climbing-wheel.md --table docs/physics/climbing-orbit.json
    /usr/bin/python3 postprocess/figures/climbing_orbit.py \
        --table docs/physics/climbing-orbit.json -o results/

``--run FOLDER`` runs, into FOLDER, with ``oddsweep`` (``ODDSWEEP_BINARY``, else
build/oddsweep), one study at a time (a study whose results are already in FOLDER, from the
same study text, is not run again: the studies can be run beforehand, side by side):

- configs/climbing_wheel_orbit.yaml, one study per profile angle, its branch left out: the
  orbit of one face per period (rolls 1) at kappa_a = 0.06 from a 10 s transient of the
  rolling start;
- where it does not converge, the orbit sought from other seeds and roll counts (SEEDS:
  faces per period, transient, max_period), no branch;
- the rolling branch in kappa_a (the config's continuation block) of each angle with a
  rolling orbit (k >= 1 faces: the config's, else the first seed's that converged), from
  kappa_a = 0.06, on the level also from each of the orbits of LEVEL_STARTS (the slow gait
  near its fold, the fast gait's lowest orbit; the first of them that locates a fold is the
  table's, the config's own from 0.06 comes last, and each is in the line of the level's
  branches), down through its fold;
- a long run (configs/climbing_rolling.yaml cut to kappa_a = 0.06: 130 s, the last 120 s in
  12 batches): the mean speed with its 95% interval (Student's t with 11 degrees of freedom
  over the batches' slopes), the answer where no orbit exists;
- configs/climbing_wheel_lyapunov.yaml, one study per profile angle: the largest nontrivial
  Lyapunov exponent, the return map's recurrence and the mean speed with their intervals over
  300 s, the evidence that the gait is or is not a periodic orbit (verdict);

then writes the numbers as JSON (``--table``) and prints the table. The onset from rest and
the transients' sustained limit beside it are the thresholds of configs/climbing_wheel.yaml
and configs/climbing_rolling.yaml, read from docs/physics/climbing-wheel.json
(postprocess/figures/climbing_wheel.py --table). ``--doc PAGE`` rewrites the page's generated
blocks (the orbit table, the Lyapunov table) from ``--table`` alone. Otherwise (and after
``--run``) the branch diagram ``climbing_wheel_orbit_branch.png`` is drawn from ``--table``
into ``-o``: the speed s/T on each angle's rolling branch against kappa_a and the largest
nontrivial Floquet multiplier's modulus below it (stable solid, unstable dashed, folds x, the
orbits at kappa_a = 0.06 as dots, the gaits that do not roll there as squares, the level's
scan orbits as triangles), and beside them the level's slow gait through its fold magnified
(its box on the left).
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np

from figure_common import figure_parser, parse_arguments, rewrite_block, run, save, write_figure
import matplotlib.pyplot as plt  # after figure_common, which chooses the backend

# (figure_common put the repository on sys.path)
from postprocess.oddsweep_results import (open_results, read_branches, read_lyapunov, read_orbits,
                                          read_return_map)

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "configs" / "climbing_wheel_orbit.yaml"
ROLLING = REPO / "configs" / "climbing_rolling.yaml"
LYAPUNOV = REPO / "configs" / "climbing_wheel_lyapunov.yaml"
ONSETS = REPO / "docs" / "physics" / "climbing-wheel.json"
BEGIN_MARK = ("<!-- generated from climbing-orbit.json by postprocess/figures/"
              "climbing_orbit.py --doc -->")
END_MARK = "<!-- end of the generated orbit table -->"
LYAPUNOV_BEGIN_MARK = ("<!-- the Lyapunov table, generated from climbing-orbit.json by "
                       "climbing_orbit.py --doc -->")
LYAPUNOV_END_MARK = "<!-- end of the generated Lyapunov table -->"
ANGLES = [0.0, 2.5, 5.0, 7.5]  # the config's sweep
CONFIG_ANGLES = "profile_angle: [0, 2.5, 5, 7.5]"
KAPPA_A = 0.06
# Where the config's orbit (one face from a 10 s transient) does not converge, the orbit is
# sought again from other seeds: (faces per period k, transient in s, max_period in s, the
# angles). k = 0 is a gait that cycles in place while it drifts along the incline (sliding
# back, creeping up: the long run's roll rate is nil at 5 and 7.5 deg), k = 1, 2, 3 roll one,
# two, three faces per period; max_period leaves room for k faces at the slowest rolling
# transient's 0.7 rad/s (2.5 deg), 3 s for k = 0 (the shear's cycle: 2.5 s at 7.5 deg).
ROLLING_ANGLES, STILL_ANGLES = [2.5], [5.0, 7.5]
SEEDS = [(0, 10, 3.0, STILL_ANGLES), (2, 10, 5.0, ROLLING_ANGLES + STILL_ANGLES),
         (3, 10, 7.0, ROLLING_ANGLES), (1, 20, 3.0, ROLLING_ANGLES)]
# The level's branches start from orbits near their folds as well (a 10 s transient from the
# rolling start seeds each): from 0.06 the config's branch reaches only the fast gait's fold
# (its 57th point of 80), the slow gait's, just above the transients' sustained limit 0.0199,
# is not on it.
# (kappa_a, first step, points); the branch then takes steps of at most LEVEL_STEP: from
# 0.0205 through the slow gait's fold and some way back along its unstable side; from 0.025,
# the fast gait's lowest converged orbit of the scan below, down to where that branch ends.
LEVEL_STARTS = [(0.0205, -5.0e-4, 14), (0.025, -5.0e-4, 20)]
LEVEL_STEP = 2.0e-3
# The level's orbit alone at kappa_a values from the transients' sustained limit up (each
# seeded by its own 10 s transient, max_period LEVEL_SCAN_PERIOD s: a face may take long as
# the wheel stalls on it): how its speed, period and multipliers change down to where it ends.
LEVEL_SCAN = [0.0188, 0.0191, 0.0194, 0.0197, 0.02, 0.0203, 0.0225, 0.025, 0.0275, 0.03]
LEVEL_SCAN_PERIOD = 6.0
LONG_BATCHES = 12
# The return map's recurrence: the least p at most RETURN_PERIODS such that the return times
# repeat every p crossings to RETURN_TOLERANCE s (a finite set of p points: a periodic gait);
# the crossings are located far more finely (cubic Hermite between 1 ms samples) and a stable
# orbit's deviations have decayed by e^(lambda 20 s) < 1e-5 after the transient.
RETURN_PERIODS, RETURN_TOLERANCE = 24, 1.0e-3
# Student's t at 97.5 % with LONG_BATCHES - 1 = 11 degrees of freedom.
T_975 = 2.201


def cut(text: str, replacements) -> str:
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return text


def without_branch(text: str) -> str:
    return text[:text.index("  continuation:")] + text[text.index("output:"):]


def angles_line(angles) -> str:
    return "profile_angle: [" + ", ".join(f"{a:g}" for a in angles) + "]"


def angle_study(angle: float) -> str:
    """configs/climbing_wheel_orbit.yaml at one profile angle, no branch: its orbit at
    kappa_a = 0.06."""
    return cut(without_branch(CONFIG.read_text()),
               [("study: climbing_wheel_orbit", f"study: climbing_wheel_orbit_{angle:g}deg"),
                (CONFIG_ANGLES, angles_line([angle]))])


def branch_study(rolls: int, transient: int, max_period: float, angle: float,
                 start=None) -> str:
    """configs/climbing_wheel_orbit.yaml at one angle with its branch, from the orbit of
    `rolls` faces from a `transient` s transient; `start` (kappa_a, first step, largest step,
    points) replaces the config's kappa_a and branch settings."""
    name = f"climbing_wheel_orbit_{angle:g}deg_branch"
    if (rolls, transient) != (1, 10):
        name += f"_k{rolls}_t{transient}"
    replacements = [("study: climbing_wheel_orbit", f"study: {name}"),
                    (CONFIG_ANGLES, angles_line([angle])),
                    ("  rolls: 1 ", f"  rolls: {rolls} "),
                    ("  max_period: 2 ", f"  max_period: {max_period:g} "),
                    ("  transient: 10 ", f"  transient: {transient} ")]
    if start is not None:
        kappa, first, step, points = start
        replacements[0] = ("study: climbing_wheel_orbit", f"study: {name}_from_{kappa:g}")
        replacements += [("  kappa_a: 0.06 ", f"  kappa_a: {kappa:g} "),
                         ("    start_step: -2.0e-3 ", f"    start_step: {first:g} "),
                         ("    step: 1.0e-2 ", f"    step: {step:g} "),
                         ("    max_points: 80 ", f"    max_points: {points} ")]
    return cut(CONFIG.read_text(), replacements)


def scan_study(kappa: float) -> str:
    """configs/climbing_wheel_orbit.yaml on the level at kappa_a = `kappa`, max_period
    LEVEL_SCAN_PERIOD, no branch."""
    return cut(angle_study(0.0), [("study: climbing_wheel_orbit_0deg",
                                   f"study: climbing_wheel_orbit_0deg_at_{kappa:g}"),
                                  ("  kappa_a: 0.06 ", f"  kappa_a: {kappa:g} "),
                                  ("  max_period: 2 ", f"  max_period: {LEVEL_SCAN_PERIOD:g} ")])


def seed_name(rolls: int, transient: int) -> str:
    return f"climbing_orbit_k{rolls}_t{transient}"


def seed_study(rolls: int, transient: int, max_period: float, angles) -> str:
    """configs/climbing_wheel_orbit.yaml at `angles` with another roll count, transient and
    max_period, no branch."""
    return cut(without_branch(CONFIG.read_text()),
               [("study: climbing_wheel_orbit", f"study: {seed_name(rolls, transient)}"),
                (CONFIG_ANGLES, angles_line(angles)),
                ("  rolls: 1 ", f"  rolls: {rolls} "),
                ("  max_period: 2 ", f"  max_period: {max_period:g} "),
                ("  transient: 10 ", f"  transient: {transient} ")])


def long_study(angles=ANGLES) -> str:
    """configs/climbing_rolling.yaml at kappa_a = 0.06 over 130 s, the last 120 s observed."""
    text = ROLLING.read_text()
    start, end = text.index("record:"), text.index("output:")
    text = text[:start] + text[end:]
    return cut(text, [("study: climbing_rolling", "study: climbing_rolling_long"),
                      (CONFIG_ANGLES, angles_line(angles)),
                      ("kappa_a: [-0.1, 0, 0.04, 0.06, 0.08, 0.1, 0.12]", f"kappa_a: [{KAPPA_A}]"),
                      ("window: 20 ", "window: 120 "), ("t_end: 30 ", "t_end: 130 "),
                      ("profile_behind: 6.0 ", "profile_behind: 30.0 "),
                      ("profile_ahead: 6.0 ", "profile_ahead: 30.0 "),
                      ("start_speed: 0.12 ", f"batches: {LONG_BATCHES}\n  start_speed: 0.12 ")])


def lyapunov_study(angle: float) -> str:
    """configs/climbing_wheel_lyapunov.yaml at one profile angle (a job's exponent and drift
    depend on its own point alone)."""
    return cut(LYAPUNOV.read_text(),
               [("study: climbing_wheel_lyapunov", f"study: climbing_wheel_lyapunov_{angle:g}deg"),
                (CONFIG_ANGLES, angles_line([angle]))])


def _without_comments(text: str) -> list:
    """A study's lines without their comments and blank lines (what it means)."""
    lines = (line.split("#", 1)[0].rstrip() for line in text.splitlines())
    return [line for line in lines if line]


def study_name(text: str) -> str:
    return text.split("\nstudy: ", 1)[1].split("\n", 1)[0].strip()


def oddsweep(folder: Path, text: str, collect: bool = False) -> Path | None:
    """Runs the study `text` into FOLDER/<its name>.h5, unless that file is there already from
    the same study up to comments (FOLDER/<name>.yaml); returns the results file. With
    `collect`, runs nothing: None where the results are not there."""
    name = study_name(text)
    study, results = folder / f"{name}.yaml", folder / f"{name}.h5"
    if results.exists() and study.exists() and \
            _without_comments(study.read_text()) == _without_comments(text):
        return results
    if collect:
        return None
    study.write_text(text)
    binary = os.environ.get("ODDSWEEP_BINARY", str(REPO / "build" / "oddsweep"))
    subprocess.run([binary, "run", str(study), "-o", str(results), "--quiet", "--overwrite",
                    "--threads", "1"], check=True)
    return results


def _finite(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.ravel(values)]


def _nontrivial(real, imag, trivial) -> list:
    """The nontrivial multipliers as [re, im], descending modulus."""
    keep = ~np.asarray(trivial, dtype=bool) & np.isfinite(real)
    mu = np.asarray(real)[keep] + 1j * np.asarray(imag)[keep]
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    return [[float(m.real), float(m.imag)] for m in mu]


def orbit_numbers(path: Path | None, angles=None) -> dict:
    """Per job (one per angle): status, reason, iterations, residual, speed s/T, period,
    stability, largest nontrivial |mu| and the four largest nontrivial multipliers; status
    "not run" at each of `angles` where there are no results (path None)."""
    if path is None:
        return {"angle": list(angles), "status": ["not run"] * len(angles),
                "reason": [""] * len(angles)}
    o = read_orbits(path)
    period = o["period"].values
    return {"angle": [float(a) for a in o["profile_angle"].values],
            "rolls": int(o.attrs["rolls"]),
            "status": [str(s) for s in o["status"].values],
            "reason": [str(s) for s in o["reason"].values],
            "iterations": [int(i) for i in o["iterations"].values],
            "residual": _finite(o["residual"].values),
            "speed": _finite(o["shift_along"].values / period),
            "period": _finite(period),
            "stability": [str(s) for s in o["stability"].values],
            "largest_nontrivial": _finite(o["largest_nontrivial"].values),
            "multipliers": [_nontrivial(o["multiplier_real"].values[i],
                                        o["multiplier_imag"].values[i],
                                        o["multiplier_trivial"].values[i])[:4]
                            for i in range(o.sizes["profile_angle"])]}


def branch_numbers(path: Path) -> dict:
    """The file's one branch: its parameter, largest step, points (parameter, speed s/T,
    period, stability, largest nontrivial |mu|), bifurcations (kind, where, the nontrivial
    multipliers of the points on either side) and why it ends."""
    b = read_branches(path)
    assert b.sizes["branch"] == 1, path
    parameter = str(b.attrs["parameter"])
    count = int(b["points"].values[0])
    period = b["period"].values[0, :count]
    out = {"parameter": parameter, "step": float(b.attrs["step"]),
           "end": str(b["end"].values[0]),
           "points": {"parameter": _finite(b[parameter].values[0, :count]),
                      "speed": _finite(b["shift_along"].values[0, :count] / period),
                      "period": _finite(period),
                      "stability": [str(s) for s in b["stability"].values[0, :count]],
                      "largest_nontrivial": _finite(b["largest_nontrivial"].values[0, :count])},
           "bifurcations": []}
    multipliers = [_nontrivial(b["multiplier_real"].values[0, k], b["multiplier_imag"].values[0, k],
                               b["multiplier_trivial"].values[0, k])[:3] for k in range(count)]
    for k in range(b.sizes.get("bifurcation", 0)):
        after = int(b["bifurcation_after"].values[k])
        out["bifurcations"].append({
            "kind": str(b["bifurcation_kind"].values[k]),
            "parameter": float(b[f"bifurcation_{parameter}"].values[k]),
            "period": float(b["bifurcation_period"].values[k]),
            "located": bool(b["bifurcation_located"].values[k]),
            "after": after,
            "multipliers_before": multipliers[after],
            "multipliers_after": multipliers[min(after + 1, count - 1)]})
    return out


def long_numbers(path: Path) -> dict:
    """Per angle of the long run: mean speed, its batch-means standard error, the 95%
    interval's half width, and the roll rate (nil: the wheel does not roll)."""
    with open_results(path) as ds:
        def column(name):
            return _finite(ds[name].transpose("profile_angle", "kappa_a").values[:, 0])
        out = {"angle": [float(a) for a in ds["profile_angle"].values],
               "speed": column("speed"), "speed_error": column("speed_error"),
               "roll_rate": column("roll_rate"), "phase_velocity": column("phase_velocity"),
               "batches": LONG_BATCHES}
    out["interval"] = [T_975 * e for e in out["speed_error"]]
    return out


def return_recurrence(returns) -> int | None:
    """The least p <= RETURN_PERIODS with |T[n + p] - T[n]| <= RETURN_TOLERANCE for every n
    (the return times a finite set of p points), None where there is none."""
    returns = np.asarray(returns, dtype=float)
    for p in range(1, min(RETURN_PERIODS, returns.size - 1) + 1):
        if np.max(np.abs(returns[p:] - returns[:-p])) <= RETURN_TOLERANCE:
            return p
    return None


def lyapunov_numbers(paths) -> dict:
    """Per angle of configs/climbing_wheel_lyapunov.yaml (`paths`: one results file per angle,
    None where not run): the largest nontrivial Lyapunov exponent with its standard error and
    interval, the drift rate along the incline (the mean speed) likewise, the run's transient,
    duration, batches and confidence, and the return map of S2 falling through 0: crossings,
    the return times' range, their recurrence p (return_recurrence) and the time of one cycle
    of the map, the sum of p successive return times (None without a recurrence)."""
    keys = ("exponent", "exponent_error", "exponent_lower", "exponent_upper", "speed",
            "speed_error", "speed_lower", "speed_upper", "crossings", "return_time_min",
            "return_time_max", "return_recurrence", "return_cycle")
    out = {"angle": [], "status": [], "reason": [], **{key: [] for key in keys}}
    for angle, path in paths:
        out["angle"].append(float(angle))
        if path is None:
            out["status"].append("not run")
            out["reason"].append("")
            for key in keys:
                out[key].append(None)
            continue
        ds = read_lyapunov(path)
        out.update(transient=float(ds.attrs["transient"]), duration=float(ds.attrs["duration"]),
                   batches=int(ds.attrs["batches"]), confidence=float(ds.attrs["confidence"]))
        ok = bool(ds["ok"].values.ravel()[0])
        out["status"].append("ok" if ok else "failed")
        out["reason"].append(str(ds["reason"].values.ravel()[0]))
        for key in keys[:4]:
            out[key] += _finite(ds[key].values)
        for key, name in zip(keys[4:8], ("rate_along", "rate_along_error", "rate_along_lower",
                                         "rate_along_upper")):
            out[key] += _finite(ds[name].values)
        returns = read_return_map(path, 0)["return_time"].values[1:]
        out["crossings"].append(int(ds["crossings"].values.ravel()[0]))
        out["return_time_min"] += _finite(np.min(returns) if returns.size else np.nan)
        out["return_time_max"] += _finite(np.max(returns) if returns.size else np.nan)
        p = return_recurrence(returns)
        out["return_recurrence"].append(p)
        out["return_cycle"].append(None if p is None else float(np.sum(returns[:p])))
    return out


def generate(folder: Path, collect: bool = False) -> dict:
    """Every study's numbers (run into `folder` where missing; with `collect` only those
    already there, the others recorded as not run)."""
    folder.mkdir(parents=True, exist_ok=True)

    def orbits(text, angles):
        return orbit_numbers(oddsweep(folder, text, collect), angles)

    numbers = {"angles": ANGLES, "kappa_a": KAPPA_A,
               "orbit": [{"rolls": 1, **orbits(angle_study(a), [a])} for a in ANGLES],
               "seeds": []}
    for rolls, transient, max_period, angles in SEEDS:
        found = orbits(seed_study(rolls, transient, max_period, angles), angles)
        numbers["seeds"].append({"rolls": rolls, "transient": transient,
                                 "max_period": max_period, **found})
    numbers["branch"] = []
    for i, angle in enumerate(ANGLES):
        tried = [(1, 10, 2.0, numbers["orbit"][i])] + \
            [(s["rolls"], s["transient"], s["max_period"], s) for s in numbers["seeds"]]
        rolling = [(rolls, transient, max_period) for rolls, transient, max_period, o in tried
                   if rolls >= 1 and angle in o["angle"] and
                   o["status"][o["angle"].index(angle)] == "converged"]
        branch = None
        if rolling:
            rolls, transient, max_period = rolling[0]
            starts = [None] if angle != 0 else \
                [(kappa, first, LEVEL_STEP, points)
                 for kappa, first, points in LEVEL_STARTS] + [None]
            for start in starts:
                text = branch_study(rolls, transient, max_period, angle, start)
                results = oddsweep(folder, text, collect)
                found = {"rolls": rolls, "transient": transient, "study": study_name(text)}
                if results is not None:
                    found.update(branch_numbers(results), start=orbit_numbers(results))
                if branch is None or not any(b["kind"] == "fold" and b["located"]
                                             for b in branch.get("bifurcations", [])):
                    branch = found
                if angle == 0:
                    numbers.setdefault("level_branches", []).append(found)
        numbers["branch"].append(branch)
    numbers["level_scan"] = {"kappa_a": LEVEL_SCAN,
                             "orbit": [orbits(scan_study(kappa), [0.0]) for kappa in LEVEL_SCAN]}
    numbers["long"] = long_numbers(oddsweep(folder, long_study()))
    numbers["lyapunov"] = lyapunov_numbers(
        [(a, oddsweep(folder, lyapunov_study(a), collect)) for a in ANGLES])
    thresholds = json.loads(ONSETS.read_text())
    numbers["onset_from_rest"] = thresholds["rest"]["threshold"]
    numbers["sustained_by_transients"] = thresholds["rolling"]["threshold"]
    return numbers


def _threshold(t: dict, i: int) -> str:
    if t["value"][i] is None:
        return "none in the bracket"
    return f"{t['value'][i]:.4f} ({t['bracket_lower'][i]:.4f}-{t['bracket_upper'][i]:.4f})"


def _cell(text: str) -> str:
    """A reason as a table cell: its bars escaped (|x(T) - x(0)| would end the cell)."""
    return text.replace("|", "\\|")


def _mu(pairs) -> str:
    """The largest nontrivial multipliers, written a + bi."""
    return ", ".join(f"{re:.3f}" if abs(im) < 5e-4 else f"{re:.3f}{im:+.3f}i" for re, im in pairs)


def _fold(numbers: dict, i: int) -> str:
    branch = numbers["branch"][i]
    if branch is None:
        return "no rolling orbit to start the branch from"
    if "points" not in branch:
        return f"not followed in this regeneration (study {branch['study']} not run)"
    p = branch["points"]["parameter"]
    start = (f"from {p[0]:g}" if branch["rolls"] == 1 else
             f"{branch['rolls']} faces, from {p[0]:g}") if p else "no point"
    folds = [b for b in branch["bifurcations"] if b["kind"] == "fold"]
    if not folds:
        return f"none down to {min(p):.4f} ({start}; {branch['end']})"
    return "; ".join(f"{f['parameter']:.5f}" + ("" if f["located"] else " (not refined)") +
                     f" ({start}; {_mu(f['multipliers_before'][:1])} / "
                     f"{_mu(f['multipliers_after'][:1])})" for f in folds)


def _level_branch(branch: dict) -> str:
    """One of the level's branches: its start, each fold with the largest nontrivial
    multipliers on either side, and where and why it ends."""
    if "points" not in branch:
        return f"study {branch['study']} not run"
    p, points = branch["points"]["parameter"], branch["points"]
    if not p:
        return f"{branch['study']}: no point ({branch['end']})"
    out = (f"from {p[0]:g} in steps of at most {branch['step']:g} "
           f"({1e3 * points['speed'][0]:.3f} mm/s, T = "
           f"{points['period'][0]:.4f} s, {points['stability'][0]})")
    for b in branch["bifurcations"]:
        k = min(b["after"] + 1, len(p) - 1)
        out += (f", {b['kind']} at {b['parameter']:.5f}" +
                ("" if b["located"] else " (not refined)") +
                f" ({1e3 * points['speed'][b['after']]:.3f} mm/s, T = {b['period']:.4f} s; "
                f"mu {_mu(b['multipliers_before'][:1])} / {_mu(b['multipliers_after'][:1])}, "
                f"then {points['stability'][k]})")
    return (out + f", last point {p[-1]:.5f} ({1e3 * points['speed'][-1]:.3f} mm/s, T = "
            f"{points['period'][-1]:.4f} s, {points['stability'][-1]}; {branch['end']})")


def _tried(numbers: dict):
    """The config's orbit (k = 1, 10 s) and then each seed, as rows over their angles."""
    config = {"rolls": 1, "transient": 10, "max_period": None, "angle": numbers["angles"],
              **{key: [o.get(key, [None])[0] for o in numbers["orbit"]]
                 for key in ("status", "reason", "speed", "period", "stability",
                             "largest_nontrivial")}}
    return [config] + numbers["seeds"]


def converged_orbit(numbers: dict, angle: float) -> dict | None:
    """The first orbit at kappa_a = 0.06 that converged at `angle` (the config's, then the
    seeds' in their order): rolls, speed s/T, period, stability, largest nontrivial |mu|."""
    for row in _tried(numbers):
        if angle in row["angle"] and row["status"][row["angle"].index(angle)] == "converged":
            j = row["angle"].index(angle)
            return {"rolls": row["rolls"], **{key: row[key][j] for key in (
                "speed", "period", "stability", "largest_nontrivial")}}
    return None


def _orbit(numbers: dict, i: int) -> str:
    long = numbers["long"]
    k = long["angle"].index(numbers["angles"][i])
    mean = (f"long run {1e3 * long['speed'][k]:.3f} ± {1e3 * long['interval'][k]:.3f} mm/s "
            f"(95%, 120 s)")
    orbit = converged_orbit(numbers, numbers["angles"][i])
    if orbit is None:
        return f"no orbit from the seeds tried (below); {mean}"
    faces = ("no roll (k = 0)" if orbit["rolls"] == 0 else
             "one face" if orbit["rolls"] == 1 else f"{orbit['rolls']} faces")
    return (f"{1e3 * orbit['speed']:.3f} mm/s, {faces} per T = {orbit['period']:.4f} s, "
            f"{orbit['stability']} (largest nontrivial abs(mu) "
            f"{orbit['largest_nontrivial']:.3f}); {mean}")


def verdict(numbers: dict, i: int) -> str:
    """What the Lyapunov run says of the gait at angle i: "chaotic" where the exponent's
    interval lies above 0 (no orbit: nearby gaits separate), "periodic" where it lies below 0
    and the angle's stable orbit rolls (k >= 1 faces per period), "stalled" where it lies below
    0 and that orbit does not roll (k = 0: the wheel cycles in place on its face, drifting),
    "undecided" otherwise (the interval holds 0, or no orbit to name the stable gait)."""
    lyapunov = numbers["lyapunov"]
    k = lyapunov["angle"].index(numbers["angles"][i])
    if lyapunov["status"][k] != "ok":
        return lyapunov["status"][k]
    if lyapunov["exponent_lower"][k] > 0:
        return "chaotic"
    orbit = converged_orbit(numbers, numbers["angles"][i])
    if lyapunov["exponent_upper"][k] < 0 and orbit and orbit["stability"] == "stable":
        return "periodic" if orbit["rolls"] >= 1 else "stalled"
    return "undecided"


def render_table(numbers: dict) -> str:
    """The generated block of docs/physics/climbing-wheel.md from the numbers."""
    kappa = f"{numbers['kappa_a']:g}"
    lines = [BEGIN_MARK, "",
             "| profile angle | onset from rest: kappa_a | sustained by the transients: kappa_a "
             "| fold of the rolling branch: kappa_a (start; largest nontrivial mu before / after) "
             f"| orbit at kappa_a = {kappa}: speed s/T |",
             "|---|---|---|---|---|"]
    for i, angle in enumerate(numbers["angles"]):
        lines.append(f"| {angle:g} deg | {_threshold(numbers['onset_from_rest'], i)} | "
                     f"{_threshold(numbers['sustained_by_transients'], i)} | "
                     f"{_fold(numbers, i)} | {_orbit(numbers, i)} |")
    scan = numbers["level_scan"]
    cells = []
    for value, o in zip(scan["kappa_a"], scan["orbit"]):
        if o["status"][0] == "converged":
            cells.append(f"{value:g}: {1e3 * o['speed'][0]:.3f} mm/s, T = {o['period'][0]:.4f} s, "
                         f"{o['stability'][0]}, largest nontrivial mu "
                         f"{_mu(o['multipliers'][0][:1])}")
        else:
            cells.append(f"{value:g}: {o['status'][0]} ({_cell(o['reason'][0])})")
    lines += ["", "The level's one-face orbit alone from the transients' sustained limit up (each "
              f"from its own 10 s transient, max_period {LEVEL_SCAN_PERIOD:g} s), kappa_a: " +
              "; ".join(cells) + "."]
    branches = [_level_branch(b) for b in numbers.get("level_branches", [])]
    if branches:
        lines += ["", "The level's one-face branches (steps in the weighted arclength), from "
                  "each start: " + "; ".join(branches) + "."]
    lines += ["", f"Seeds tried at kappa_a = {kappa} (faces per period k, transient, max_period; "
              "the orbit's speed s/T, period and stability, or why it did not converge):", "",
              "| k, transient, max_period | " +
              " | ".join(f"{a:g} deg" for a in numbers["angles"]) + " |",
              "|---" * (len(numbers["angles"]) + 1) + "|"]
    for row in _tried(numbers):
        cells = []
        for angle in numbers["angles"]:
            if angle not in row["angle"]:
                cells.append("")
                continue
            j = row["angle"].index(angle)
            if row["status"][j] == "converged":
                cells.append(f"{1e3 * row['speed'][j]:.3f} mm/s, T = {row['period'][j]:.4f} s, "
                             f"{row['stability'][j]}")
            else:
                cells.append(f"{row['status'][j]}: {_cell(row['reason'][j])}")
        period = "2 s (the config)" if row["max_period"] is None else f"{row['max_period']:g} s"
        lines.append(f"| {row['rolls']}, {row['transient']} s, {period} | " + " | ".join(cells) +
                     " |")
    long = numbers["long"]
    lines += ["", f"Long run from the rolling start at kappa_a = {kappa} (120 s window, "
              f"{long['batches']} batches): mean speed (mm/s) ± its 95% interval, roll rate: " +
              ", ".join(f"{a:g} deg {1e3 * v:.3f} ± {1e3 * e:.3f}, {r:.3g} rad/s"
                        for a, v, e, r in zip(long["angle"], long["speed"], long["interval"],
                                              long["roll_rate"])) + ".", "", END_MARK]
    return "\n".join(lines)


def _return_map(lyapunov: dict, k: int) -> str:
    """The return map of run k: its crossings, the return times' range and recurrence."""
    crossings = lyapunov["crossings"][k]
    if crossings == 0:
        return "0: S2 stays on one side of 0"
    if crossings < 3:
        return f"{crossings}: too few for a map"
    p = lyapunov["return_recurrence"][k]
    recurrence = (f"no repeat within {RETURN_PERIODS} crossings" if p is None else
                  f"a fixed point, {lyapunov['return_cycle'][k]:.4f} s" if p == 1 else
                  f"repeat every {p} crossings, in {lyapunov['return_cycle'][k]:.4f} s")
    return (f"{crossings}, {lyapunov['return_time_min'][k]:.3f}-"
            f"{lyapunov['return_time_max'][k]:.3f}, {recurrence} (to "
            f"{RETURN_TOLERANCE * 1e3:g} ms)")


def render_lyapunov(numbers: dict) -> str:
    """The generated Lyapunov block of docs/physics/climbing-wheel.md from the numbers."""
    lyapunov = numbers["lyapunov"]
    percent = f"{100 * lyapunov.get('confidence', 0.95):g}%"
    lines = [LYAPUNOV_BEGIN_MARK, "",
             f"| profile angle | largest nontrivial Lyapunov exponent (1/s) ± its standard "
             f"error ({percent} interval) | ln abs(mu) / T of the orbit (1/s) | gait | mean "
             f"speed (mm/s; {percent} interval) | return map: crossings, return times (s), "
             f"recurrence |",
             "|---|---|---|---|---|---|"]
    for i, angle in enumerate(numbers["angles"]):
        k = lyapunov["angle"].index(angle)
        if lyapunov["status"][k] != "ok":
            lines.append(f"| {angle:g} deg | {lyapunov['status'][k]} "
                         f"{_cell(lyapunov['reason'][k])} | | | | |")
            continue
        orbit = converged_orbit(numbers, angle)
        floquet = ("no orbit" if orbit is None else
                   f"{np.log(orbit['largest_nontrivial']) / orbit['period']:.3f} "
                   f"({orbit['stability']}, k = {orbit['rolls']})")
        lines.append(
            f"| {angle:g} deg | {lyapunov['exponent'][k]:.3f} ± "
            f"{lyapunov['exponent_error'][k]:.3f} ({lyapunov['exponent_lower'][k]:.3f} .. "
            f"{lyapunov['exponent_upper'][k]:.3f}) | {floquet} | {verdict(numbers, i)} | "
            f"{1e3 * lyapunov['speed'][k]:.3f} ({1e3 * lyapunov['speed_lower'][k]:.3f} .. "
            f"{1e3 * lyapunov['speed_upper'][k]:.3f}) | {_return_map(lyapunov, k)} |")
    if "duration" in lyapunov:
        lines += ["", f"Each angle one run of configs/climbing_wheel_lyapunov.yaml from the "
                  f"rolling start at kappa_a = {numbers['kappa_a']:g}: {lyapunov['duration']:g} s "
                  f"after a {lyapunov['transient']:g} s transient, {lyapunov['batches']} batches "
                  f"(Student's t)."]
    return "\n".join(lines + ["", LYAPUNOV_END_MARK])


def _segments(ax, x, y, stable, colour, label=None) -> None:
    """x, y drawn solid where stable and dashed where not, each kind over its points and the
    segments that touch one, so the line is whole."""
    stable = np.asarray(stable, dtype=bool)
    for kind, style in ((stable, "-"), (~stable, "--")):
        touches = kind | np.r_[False, kind[:-1]] if len(kind) else kind
        ax.plot(x, np.where(touches, y, np.nan), style, color=colour,
                label=label if style == "-" else None)


def _draw_branches(numbers: dict, top, bottom, colours) -> None:
    """Every angle's branches, its orbit at kappa_a = 0.06, its gait that does not roll and the
    level's scan onto the speed (`top`) and multiplier (`bottom`) axes."""
    for i, (angle, colour) in enumerate(zip(numbers["angles"], colours)):
        branches = numbers.get("level_branches", []) if angle == 0 else [numbers["branch"][i]]
        drawn = [b for b in branches if b and b.get("points", {}).get("parameter")]
        for n, branch in enumerate(drawn):
            points = branch["points"]
            p = np.array(points["parameter"], dtype=float)
            v = 1e3 * np.array(points["speed"], dtype=float)
            mu = np.array(points["largest_nontrivial"], dtype=float)
            stable = [s == "stable" for s in points["stability"]]
            _segments(top, p, v, stable, colour, None if n else f"{angle:g} deg")
            _segments(bottom, p, mu, stable, colour)
            for fold in branch["bifurcations"]:
                if fold["kind"] != "fold":
                    continue
                k = int(np.argmin(np.abs(p - fold["parameter"])))
                top.plot([fold["parameter"]], [v[k]], "x", color=colour, ms=9, mew=2)
                bottom.plot([fold["parameter"]], [1.0], "x", color=colour, ms=9, mew=2)
        orbit = numbers["orbit"][i]
        if orbit["status"][0] == "converged":
            top.plot([numbers["kappa_a"]], [1e3 * orbit["speed"][0]], "o", color=colour, ms=4,
                     label=None if drawn else f"{angle:g} deg")
            bottom.plot([numbers["kappa_a"]], [orbit["largest_nontrivial"][0]], "o",
                        color=colour, ms=4)
        for seed in numbers["seeds"]:
            if seed["rolls"] == 0 and angle in seed["angle"]:
                j = seed["angle"].index(angle)
                if seed["status"][j] == "converged":
                    top.plot([numbers["kappa_a"]], [1e3 * seed["speed"][j]], "s", color=colour,
                             ms=5, label=f"{angle:g} deg: no roll (k = 0)")
                    break
    scan = numbers["level_scan"]
    for value, o in zip(scan["kappa_a"], scan["orbit"]):
        if o["status"][0] == "converged":
            marker = "^" if o["stability"][0] == "stable" else "v"
            top.plot([value], [1e3 * o["speed"][0]], marker, color=colours[0], ms=4)
            bottom.plot([value], [o["largest_nontrivial"][0]], marker, color=colours[0], ms=4)


def _fold_window(numbers: dict):
    """The level's branch through its fold, its extent with a margin: ((kappa_a lower, upper),
    (speed lower, upper) in mm/s, (|mu| lower, upper)); None without a level branch."""
    branch = numbers["branch"][numbers["angles"].index(0.0)]
    if not branch or not branch.get("points", {}).get("parameter"):
        return None
    points = branch["points"]

    def extent(values, also=()):
        values = np.r_[np.array(values, dtype=float), also]
        low, high = np.nanmin(values), np.nanmax(values)
        margin = 0.08 * (high - low)
        return low - margin, high + margin
    return (extent(points["parameter"]), extent(1e3 * np.array(points["speed"], dtype=float)),
            extent(points["largest_nontrivial"], [1.0]))


def branch_figure(numbers: dict, out: str) -> None:
    """The branches over the whole kappa_a range (left) and the level's fold loop magnified
    (right: its stretch of the left panel is boxed there)."""
    fig, ((top, zoom_top), (bottom, zoom_bottom)) = plt.subplots(
        2, 2, figsize=(10.0, 6.4), sharex="col",
        gridspec_kw={"height_ratios": [2, 1], "width_ratios": [2, 1]})
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(numbers["angles"])))
    _draw_branches(numbers, top, bottom, colours)
    window = _fold_window(numbers)
    if window is None:
        zoom_top.set_axis_off()
        zoom_bottom.set_axis_off()
    else:
        _draw_branches(numbers, zoom_top, zoom_bottom, colours)
        (k0, k1), (v0, v1), (m0, m1) = window
        zoom_top.set_xlim(k0, k1)
        zoom_top.set_ylim(v0, v1)
        zoom_bottom.set_ylim(m0, m1)
        zoom_top.set_title("the level's slow gait through its fold (boxed left)",
                           fontsize="small")
        zoom_bottom.axhline(1.0, color="k", lw=0.5)
        zoom_bottom.set_xlabel("$\\kappa_a$ (N m/rad)")
        zoom_bottom.tick_params(axis="x", labelsize="small", labelrotation=30)
        top.add_patch(plt.Rectangle((k0, v0), k1 - k0, v1 - v0, fill=False, color="grey",
                                    lw=0.8))
    top.set_ylabel("speed on the orbit s/T (mm/s)")
    top.set_title("rolling branch of the odd wheel (stable solid, unstable dashed, folds x)",
                  fontsize="small")
    grey = "0.45"
    meanings = [plt.Line2D([], [], ls="", marker="o", ms=4, color=grey,
                           label=f"orbit at $\\kappa_a$ = {numbers['kappa_a']:g} "
                                 "(10 s transient)"),
                plt.Line2D([], [], ls="", marker="^", ms=4, color=grey,
                           label="level: orbit from its own 10 s transient (stable)"),
                plt.Line2D([], [], ls="", marker="x", ms=7, mew=2, color=grey, label="fold")]
    if any(o["status"][0] == "converged" and o["stability"][0] != "stable"
           for o in numbers["level_scan"]["orbit"]):
        meanings.insert(2, plt.Line2D([], [], ls="", marker="v", ms=4, color=grey,
                                      label="level: orbit from its own 10 s transient "
                                            "(unstable)"))
    handles, _ = top.get_legend_handles_labels()
    top.legend(handles=handles + meanings, fontsize="x-small", loc="center right")
    bottom.axhline(1.0, color="k", lw=0.5)
    bottom.set_ylabel("largest nontrivial |mu|")
    bottom.set_xlabel("odd stiffness $\\kappa_a$ (N m/rad)")
    save(fig, out)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [])
    parser.add_argument("--run", help="folder to run the studies into, then --table is written")
    parser.add_argument("--table", required=True, help="JSON of the table's numbers")
    parser.add_argument("--doc", help="page whose generated block is rewritten from --table")
    parser.add_argument("--collect", action="store_true",
                        help="with --run: run nothing, take the studies already in its folder "
                             "(the others recorded as not run)")
    args = parse_arguments(parser, argv)
    if args.run:
        numbers = generate(Path(args.run), args.collect)
        with open(args.table, "w", encoding="utf-8") as f:
            json.dump(numbers, f, indent=1)
            f.write("\n")
        print(render_table(numbers))
        print(render_lyapunov(numbers))
    with open(args.table, encoding="utf-8") as f:
        numbers = json.load(f)
    if args.doc:
        rewrite_block(args.doc, BEGIN_MARK, END_MARK, render_table(numbers))
        rewrite_block(args.doc, LYAPUNOV_BEGIN_MARK, LYAPUNOV_END_MARK, render_lyapunov(numbers))
    if args.run or not args.doc:
        write_figure(lambda out: branch_figure(numbers, out), args.output,
                     "climbing_wheel_orbit", "branch")


if __name__ == "__main__":
    run(main)
