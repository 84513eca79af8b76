"""The climbing odd wheel's rolling gait as relative periodic orbits: the per-angle table of
docs/physics/climbing-wheel.md#the-rolling-orbit and the rolling branch's figure
(configs/climbing_wheel_orbit.yaml).

Usage::

    /usr/bin/python3 postprocess/figures/climbing_orbit.py --run results/climbing_orbit \
        --table docs/physics/climbing-orbit.json -o results/
    /usr/bin/python3 postprocess/figures/climbing_orbit.py \
        --doc docs/physics/climbing-wheel.md --table docs/physics/climbing-orbit.json

``--run FOLDER`` runs, into FOLDER, with ``oddsweep`` (``ODDSWEEP_BINARY``, else
build/oddsweep):

- configs/climbing_wheel_orbit.yaml: at each profile angle the orbit of one face per period
  (rolls 1) at kappa_a = 0.06 from a 10 s transient of the rolling start, and the rolling
  branch from it in kappa_a, down through its fold;
- the same orbits sought from other seeds and roll counts (2 and 3 faces per period after the
  10 s transient, one face after a 20 s one; no branch): where none converges, that is the
  evidence that the gait is no relative periodic orbit of up to three faces;
- a long run (configs/climbing_rolling.yaml cut to kappa_a = 0.06: 130 s, the last 120 s in
  12 batches): the mean speed with its 95% interval (Student's t with 11 degrees of freedom
  over the batches' slopes), the answer where no orbit exists;

then writes the numbers as JSON (``--table``), the figure ``climbing_wheel_orbit_branch.png``
(the speed s/T on each angle's branch against kappa_a: stable solid, unstable dashed, folds
marked x, the orbits at kappa_a = 0.06 as dots) and prints the table. The onset from rest
beside it is the threshold of configs/climbing_wheel.yaml, read from
docs/physics/climbing-wheel.json (postprocess/figures/climbing_wheel.py --table).
``--doc PAGE`` rewrites the page's generated block from ``--table`` alone.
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
from postprocess.oddsweep_results import open_results, read_branches, read_orbits

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "configs" / "climbing_wheel_orbit.yaml"
ROLLING = REPO / "configs" / "climbing_rolling.yaml"
ONSETS = REPO / "docs" / "physics" / "climbing-wheel.json"
BEGIN_MARK = ("<!-- generated from climbing-orbit.json by postprocess/figures/"
              "climbing_orbit.py --doc -->")
END_MARK = "<!-- end of the generated orbit table -->"
KAPPA_A = 0.06
SEEDS = [(2, 10), (3, 10), (1, 20)]
LONG_BATCHES = 12
# Student's t at 97.5 % with LONG_BATCHES - 1 = 11 degrees of freedom.
T_975 = 2.201


def cut(text: str, replacements) -> str:
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return text


def seed_study(rolls: int, transient: int) -> str:
    """configs/climbing_wheel_orbit.yaml with another roll count and transient, no branch."""
    text = CONFIG.read_text()
    start = text.index("  continuation:")
    end = text.index("output:")
    text = text[:start] + text[end:]
    name = f"climbing_orbit_k{rolls}_t{transient}"
    return cut(text, [("study: climbing_wheel_orbit", f"study: {name}"),
                      ("  rolls: 1 ", f"  rolls: {rolls} "),
                      ("  transient: 10 ", f"  transient: {transient} ")])


def long_study() -> str:
    """configs/climbing_rolling.yaml at kappa_a = 0.06 over 130 s, the last 120 s observed."""
    text = ROLLING.read_text()
    start, end = text.index("record:"), text.index("output:")
    text = text[:start] + text[end:]
    return cut(text, [("study: climbing_rolling", "study: climbing_rolling_long"),
                      ("kappa_a: [-0.1, 0, 0.04, 0.06, 0.08, 0.1, 0.12]", f"kappa_a: [{KAPPA_A}]"),
                      ("window: 20 ", "window: 120 "), ("t_end: 30 ", "t_end: 130 "),
                      ("profile_behind: 6.0 ", "profile_behind: 30.0 "),
                      ("profile_ahead: 6.0 ", "profile_ahead: 30.0 "),
                      ("start_speed: 0.12 ", f"batches: {LONG_BATCHES}\n  start_speed: 0.12 ")])


def oddsweep(study: Path, results: Path) -> None:
    binary = os.environ.get("ODDSWEEP_BINARY", str(REPO / "build" / "oddsweep"))
    subprocess.run([binary, "run", str(study), "-o", str(results), "--quiet", "--overwrite"],
                   check=True)


def _finite(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.ravel(values)]


def orbit_numbers(path: Path) -> dict:
    """Per angle: the status, speed s/T, period, stability and largest nontrivial |mu|."""
    o = read_orbits(path)
    period = o["period"].values
    return {"status": [str(s) for s in o["status"].values],
            "reason": [str(s) for s in o["reason"].values],
            "speed": _finite(o["shift_along"].values / period),
            "period": _finite(period),
            "stability": [str(s) for s in o["stability"].values],
            "largest_nontrivial": _finite(o["largest_nontrivial"].values)}


def branch_numbers(path: Path) -> dict:
    """Per angle: the branch's points (kappa_a, speed, stability), its folds and its end."""
    b = read_branches(path)
    out = {"points": [], "folds": [], "end": [str(e) for e in b["end"].values]}
    for i in range(b.sizes["branch"]):
        count = int(b["points"].values[i])
        out["points"].append({
            "kappa_a": _finite(b["kappa_a"].values[i, :count]),
            "speed": _finite(b["shift_along"].values[i, :count] / b["period"].values[i, :count]),
            "stability": [str(s) for s in b["stability"].values[i, :count]]})
        folds = []
        if b.sizes.get("bifurcation", 0):
            for k in range(b.sizes["bifurcation"]):
                if int(b["bifurcation_branch"].values[k]) == i and \
                        str(b["bifurcation_kind"].values[k]) == "fold":
                    folds.append({"kappa_a": float(b["bifurcation_kappa_a"].values[k]),
                                  "located": bool(b["bifurcation_located"].values[k])})
        out["folds"].append(folds)
    return out


def long_numbers(path: Path) -> dict:
    with open_results(path) as ds:
        speed = ds["speed"].transpose("profile_angle", "kappa_a").values[:, 0]
        error = ds["speed_error"].transpose("profile_angle", "kappa_a").values[:, 0]
    return {"speed": _finite(speed), "speed_error": _finite(error), "batches": LONG_BATCHES,
            "interval": _finite(T_975 * error)}


def generate(folder: Path) -> dict:
    folder.mkdir(parents=True, exist_ok=True)
    main_results = folder / "climbing_wheel_orbit.h5"
    oddsweep(CONFIG, main_results)
    with open_results(main_results) as ds:
        numbers = {"study": str(ds.attrs["study"]), "study_sha256": str(ds.attrs["study_sha256"]),
                   "profile_angle": [float(v) for v in ds["profile_angle"].values],
                   "kappa_a": KAPPA_A}
    numbers["orbit"] = orbit_numbers(main_results)
    numbers["branch"] = branch_numbers(main_results)
    numbers["seeds"] = []
    for rolls, transient in SEEDS:
        study = folder / f"climbing_orbit_k{rolls}_t{transient}.yaml"
        study.write_text(seed_study(rolls, transient))
        results = study.with_suffix(".h5")
        oddsweep(study, results)
        found = orbit_numbers(results)
        numbers["seeds"].append({"rolls": rolls, "transient": transient,
                                 "status": found["status"], "speed": found["speed"],
                                 "stability": found["stability"]})
    study = folder / "climbing_rolling_long.yaml"
    study.write_text(long_study())
    oddsweep(study, study.with_suffix(".h5"))
    numbers["long"] = long_numbers(study.with_suffix(".h5"))
    onsets = json.loads(ONSETS.read_text())["rest"]["threshold"]
    numbers["onset_from_rest"] = {k: onsets[k] for k in ("value", "bracket_lower", "bracket_upper")}
    return numbers


def _onset(numbers: dict, i: int) -> str:
    t = numbers["onset_from_rest"]
    if t["value"][i] is None:
        return "none in [0.04, 0.12]"
    return f"{t['value'][i]:.4f} ({t['bracket_lower'][i]:.4f}-{t['bracket_upper'][i]:.4f})"


def _fold(numbers: dict, i: int) -> str:
    folds = numbers["branch"]["folds"][i]
    if not numbers["branch"]["points"][i]["kappa_a"]:
        return "no branch (no orbit to start from)"
    if not folds:
        return f"none on the branch ({numbers['branch']['end'][i]})"
    return ", ".join(f"{f['kappa_a']:.5f}" + ("" if f["located"] else " (not refined)")
                     for f in folds)


def _orbit(numbers: dict, i: int) -> str:
    o = numbers["orbit"]
    if o["status"][i] == "converged":
        return (f"{1e3 * o['speed'][i]:.2f} mm/s, {o['stability'][i]} "
                f"(T = {o['period'][i]:.4f} s, max nontrivial abs(mu) = "
                f"{o['largest_nontrivial'][i]:.3f})")
    tried = [s for s in numbers["seeds"] if s["status"][i] == "converged"]
    if tried:
        s = tried[0]
        return (f"{o['status'][i]} for one face from 10 s; {s['rolls']} faces from a "
                f"{s['transient']} s "
                f"transient: {1e3 * s['speed'][i]:.2f} mm/s, {s['stability'][i]}")
    long = numbers["long"]
    return (f"no orbit of 1, 2 or 3 faces from 10 or 20 s transients ({o['status'][i]}); "
            f"mean speed {1e3 * long['speed'][i]:.1f} ± {1e3 * long['interval'][i]:.1f} mm/s "
            f"(95%, 120 s)")


def render_table(numbers: dict) -> str:
    """The generated block of docs/physics/climbing-wheel.md from the numbers."""
    lines = [BEGIN_MARK, "",
             "| profile angle | onset from rest: kappa_a | fold of the rolling branch: kappa_a "
             f"| on the rolling branch at kappa_a = {numbers['kappa_a']:g} |",
             "|---|---|---|---|"]
    for i, angle in enumerate(numbers["profile_angle"]):
        lines.append(f"| {angle:g} deg | {_onset(numbers, i)} | {_fold(numbers, i)} | "
                     f"{_orbit(numbers, i)} |")
    lines += ["", "Seeds and roll counts tried at kappa_a = "
              f"{numbers['kappa_a']:g} (status of the orbit; speed s/T in mm/s where converged):",
              "", "| faces, transient | " +
              " | ".join(f"{a:g} deg" for a in numbers["profile_angle"]) + " |",
              "|---" * (len(numbers["profile_angle"]) + 1) + "|"]
    for s in numbers["seeds"]:
        cells = []
        for status, speed, stability in zip(s["status"], s["speed"], s["stability"]):
            cells.append(f"{1e3 * speed:.2f}, {stability}" if status == "converged" else status)
        lines.append(f"| {s['rolls']}, {s['transient']} s | " + " | ".join(cells) + " |")
    long = numbers["long"]
    lines += ["", f"Long run from the rolling start at kappa_a = {numbers['kappa_a']:g} "
              f"(120 s window, {long['batches']} batches): mean speed (mm/s) ± its 95% interval: " +
              ", ".join(f"{a:g} deg {1e3 * v:.1f} ± {1e3 * e:.1f}"
                        for a, v, e in zip(numbers["profile_angle"], long["speed"],
                                           long["interval"])) + ".", "", END_MARK]
    return "\n".join(lines)


def branch_figure(numbers: dict, out: str) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(numbers["profile_angle"])))
    for i, (angle, colour) in enumerate(zip(numbers["profile_angle"], colours)):
        points = numbers["branch"]["points"][i]
        p = np.array(points["kappa_a"], dtype=float)
        v = 1e3 * np.array(points["speed"], dtype=float)
        stable = np.array([s == "stable" for s in points["stability"]], dtype=bool)
        # each kind drawn over its points and the segments that touch one, so the line is whole
        touches = stable | np.r_[False, stable[:-1]] if len(stable) else stable
        ax.plot(p, np.where(touches, v, np.nan), "-", color=colour, label=f"{angle:g} deg")
        unstable = ~stable
        touches = unstable | np.r_[False, unstable[:-1]] if len(unstable) else unstable
        ax.plot(p, np.where(touches, v, np.nan), "--", color=colour)
        for fold in numbers["branch"]["folds"][i]:
            k = int(np.argmin(np.abs(p - fold["kappa_a"])))
            ax.plot([fold["kappa_a"]], [v[k]], "x", color=colour, ms=8)
        if numbers["orbit"]["status"][i] == "converged":
            ax.plot([numbers["kappa_a"]], [1e3 * numbers["orbit"]["speed"][i]], "o",
                    color=colour, ms=4)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("odd stiffness $\\kappa_a$ (N m/rad)")
    ax.set_ylabel("speed on the orbit s/T (mm/s)")
    ax.set_title("rolling branch of the odd wheel (stable solid, unstable dashed, folds x)",
                 fontsize="small")
    ax.legend(fontsize="small")
    save(fig, out)


def main(argv: list[str] | None = None) -> None:
    parser = figure_parser(__doc__, [])
    parser.add_argument("--run", help="folder to run the studies into, then --table is written")
    parser.add_argument("--table", required=True, help="JSON of the table's numbers")
    parser.add_argument("--doc", help="page whose generated block is rewritten from --table")
    args = parse_arguments(parser, argv)
    if args.run:
        numbers = generate(Path(args.run))
        with open(args.table, "w", encoding="utf-8") as f:
            json.dump(numbers, f, indent=1)
            f.write("\n")
        write_figure(lambda out: branch_figure(numbers, out), args.output,
                     numbers["study"], "branch")
        print(render_table(numbers))
    if args.doc:
        with open(args.table, encoding="utf-8") as f:
            rewrite_block(args.doc, BEGIN_MARK, END_MARK, render_table(json.load(f)))


if __name__ == "__main__":
    run(main)
