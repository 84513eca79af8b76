"""The vertex discs' cost in the climbing wheel, side by side with a baseline binary.

Usage::

    /usr/bin/python3 bench/disc_jacobian.py --baseline OTHER/build/oddsweep [--repeat 3]

Runs two 30 s jobs of configs/climbing_wheel.yaml (kappa_a = 0.1 at 2.5 and 5 deg, the
config's window and profile) with discs (the default) and with point vertices
(disc_inertia = 0), each by this checkout's build/oddsweep and by the baseline, one thread,
alternating, and prints the median wall times, the ratios (this build over the baseline; discs
over point vertices per binary), the integrator's steps, and the observables of both binaries
beside the baseline's at rtol 1e-8, which says how far the tolerance alone moves them.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import h5py

REPO = Path(__file__).resolve().parent.parent
STUDY = """study: disc_jacobian_{name}
model: climbing_wheel
description: 30 s jobs of configs/climbing_wheel.yaml at kappa_a = 0.1
parameters:
  profile_behind: 6.0
  profile_ahead: 6.0
  window: 20
  kappa_a: 0.1
{extra}sweep:
  profile_angle: [2.5, 5]
integrator:
  t_end: 30
{integrator}"""
OBSERVABLES = ("speed", "speed_error", "phase_velocity", "amplitude", "energy_residual",
               "solver_steps")


def write_study(folder: Path, name: str, extra: str = "", integrator: str = "") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(STUDY.format(name=name, extra=extra, integrator=integrator))
    return path


def run(binary: str, study: Path, output: Path) -> float:
    start = time.perf_counter()
    subprocess.run([binary, "run", str(study), "-o", str(output), "--threads", "1",
                    "--overwrite", "--quiet"], check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="the other build's oddsweep")
    parser.add_argument("--binary", default=str(REPO / "build/oddsweep"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    binaries = {"this": args.binary, "baseline": args.baseline}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        studies = {"discs": write_study(folder, "discs"),
                   "points": write_study(folder, "points", extra="  disc_inertia: 0\n")}
        times: dict[tuple[str, str], list[float]] = {}
        for _ in range(args.repeat):
            for build, binary in binaries.items():
                for kind, study in studies.items():
                    seconds = run(binary, study, folder / f"{build}_{kind}.h5")
                    times.setdefault((build, kind), []).append(seconds)
        tight = write_study(folder, "tight", integrator="  rtol: 1e-8\n")
        run(args.baseline, tight, folder / "baseline_tight.h5")
        median = {key: statistics.median(value) for key, value in times.items()}
        for (build, kind), seconds in median.items():
            print(f"{build:8s} {kind:6s} median {seconds:.3f} s of {times[(build, kind)]}")
        for kind in studies:
            ratio = median[("this", kind)] / median[("baseline", kind)]
            print(f"{kind}: this / baseline = {ratio:.3f}")
        for build in binaries:
            ratio = median[(build, "discs")] / median[(build, "points")]
            print(f"{build}: discs / point vertices = {ratio:.3f}")
        files = ["this_discs", "baseline_discs", "baseline_tight", "this_points", "baseline_points"]
        for name in OBSERVABLES:
            row = []
            for file in files:
                with h5py.File(folder / f"{file}.h5", "r") as f:
                    row.append(f"{file} {[float(v) for v in f[name][...]]}")
            print(name + ": " + "; ".join(row))


if __name__ == "__main__":
    main()
