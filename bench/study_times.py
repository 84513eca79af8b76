"""Wall time of the paper's studies as `oddsweep run` reports them, split into calibration and
sweep, against their time targets:

    study                 target
    flux_kappa_a          whole study < 120 s, 2 cores
    rebound (3 studies)   whole study < 180 s, 2 cores (calibration, lattice sweep, box sweeps)
    odd_ratio             calibration sweep < 120 s
    steering_nu_o         impact sweep (>= 21) < 300 s
    hexagon_cycle <= 4 s, steering_nu_o <= 5 s, flux_kappa_a <= 2 s, rebound_momenta <= 2 s
                          whole command, 2 threads (the speed targets)

The speed table gives each study's wall time and its CPU time (user + system of the
command: on a shared machine the wall time is not a measure, the CPU time over the 2 threads
bounds what a quiet machine would take) against its target.

The rebound study is the chain of scripts/demo: configs/rebound_momenta.yaml (the wall damping
calibrated, then the lattice sweep), configs/rebound_box.yaml, the lattice's passive rebounds
as targets (postprocess/calibration_targets.py) and configs/rebound_box_lattice.yaml. The
seconds are those `oddsweep run` prints on stderr ("calibration ... in X s", "N jobs in Y s");
"wall" is the whole command. Every run writes into a temporary folder.

    /usr/bin/python3 bench/study_times.py [--build-dir build] [--threads 2] [--json]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from postprocess.calibration_targets import box_lattice_study  # noqa: E402
CALIBRATION = re.compile(r"calibration .* in ([0-9.]+) s")
SWEEP = re.compile(r"(\d+) jobs in ([0-9.]+) s on (\d+) threads")
# the speed targets: seconds on 2 threads (ratios above 1: met)
ISSUE_12_TARGETS = {"hexagon_cycle": 4.0, "steering_nu_o": 5.0, "flux_kappa_a": 2.0,
                    "rebound_momenta": 2.0}


def run_study(binary: Path, study: Path, out: Path, threads: int) -> dict:
    start, before = time.perf_counter(), os.times()
    run = subprocess.run([str(binary), "run", str(study), "-o", str(out),
                          "--threads", str(threads)], capture_output=True, text=True)
    wall, after = time.perf_counter() - start, os.times()
    cpu = (after.children_user - before.children_user +
           after.children_system - before.children_system)
    if run.returncode != 0:
        sys.exit(f"{study}: oddsweep run failed ({run.returncode}):\n{run.stderr}")
    calibration = CALIBRATION.search(run.stderr)
    sweep = SWEEP.search(run.stderr)
    if not sweep:
        sys.exit(f"{study}: no 'N jobs in S s' line in the output of oddsweep run:\n{run.stderr}")
    return {"study": study.stem, "jobs": int(sweep.group(1)),
            "calibration_s": float(calibration.group(1)) if calibration else 0.0,
            "sweep_s": float(sweep.group(2)), "wall_s": wall, "cpu_s": cpu}


def rebound_chain(binary: Path, folder: Path, threads: int) -> list[dict]:
    rows = [run_study(binary, ROOT / "configs" / "rebound_momenta.yaml",
                      folder / "rebound_momenta.h5", threads),
            run_study(binary, ROOT / "configs" / "rebound_box.yaml",
                      folder / "rebound_box.h5", threads)]
    study = box_lattice_study(folder / "rebound_momenta.h5", folder)
    rows.append(run_study(binary, study, folder / "rebound_box_lattice.h5", threads))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default=str(ROOT / "build"))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    binary = Path(args.build_dir) / "oddsweep"
    with tempfile.TemporaryDirectory(prefix="oddsweep-study-times-") as tmp:
        folder = Path(tmp)
        groups = {
            "flux_kappa_a": ([run_study(binary, ROOT / "configs" / "flux_kappa_a.yaml",
                                        folder / "flux.h5", args.threads)], 120.0),
            "rebound": (rebound_chain(binary, folder, args.threads), 180.0),
            "odd_ratio": ([run_study(binary, ROOT / "configs" / "odd_ratio.yaml",
                                     folder / "odd_ratio.h5", args.threads)], 120.0),
            "steering_nu_o": ([run_study(binary, ROOT / "configs" / "steering_nu_o.yaml",
                                         folder / "steering.h5", args.threads)], 300.0),
            "hexagon_cycle": ([run_study(binary, ROOT / "configs" / "hexagon_cycle.yaml",
                                         folder / "hexagon.h5", args.threads)], 240.0),
        }
    if args.json:
        print(json.dumps({k: {"rows": rows, "target_s": t} for k, (rows, t) in groups.items()}))
        return
    print(f"study times on {args.threads} threads (seconds as `oddsweep run` reports them)")
    print(f"{'group':<15}{'study':<22}{'jobs':>6}{'calibration':>13}{'sweep':>9}{'wall':>9}")
    for group, (rows, target) in groups.items():
        for row in rows:
            print(f"{group:<15}{row['study']:<22}{row['jobs']:>6}{row['calibration_s']:>13.2f}"
                  f"{row['sweep_s']:>9.2f}{row['wall_s']:>9.2f}")
        total = sum(row["wall_s"] for row in rows)
        verdict = "met" if total < target else "NOT MET"
        print(f"{'':<15}{'total':<22}{'':>6}{'':>13}{'':>9}{total:>9.2f}"
              f"   target < {target:g} s: {verdict}")
    rows = {row["study"]: row for rows, _ in groups.values() for row in rows}
    print(f"\nspeed targets, {args.threads} threads: wall and CPU seconds of the whole command")
    print(f"{'study':<22}{'wall':>8}{'CPU':>8}{'CPU/threads':>13}{'target':>8}"
          f"{'target/(CPU/threads)':>22}")
    for study, target in ISSUE_12_TARGETS.items():
        row = rows[study]
        per_thread = row["cpu_s"] / args.threads
        print(f"{study:<22}{row['wall_s']:8.2f}{row['cpu_s']:8.2f}{per_thread:13.2f}"
              f"{target:8.1f}{target / per_thread:22.2f}  {'met' if per_thread <= target else 'MISSED'}")


if __name__ == "__main__":
    main()
