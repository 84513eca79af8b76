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
bounds what a quiet machine would take) against its target, for the lattice studies of issue
12 (the four targets, and climbing_wheel, the demo's other long lattice study) beside a
baseline copy of the same config run by the same binary back to back: the config with the
integrator settings it had before issue 12 (BASELINE_INTEGRATOR), so that the ratio
baseline/config is what the integrator's settings won, apart from the code (which both runs
share). The demo's studies are timed too, and their total against the demo's 20 s.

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

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from postprocess.calibration_targets import box_lattice_study  # noqa: E402
CALIBRATION = re.compile(r"calibration .* in ([0-9.]+) s")
SWEEP = re.compile(r"(\d+) jobs in ([0-9.]+) s on (\d+) threads")
# the speed targets: seconds on 2 threads (ratios above 1: met)
ISSUE_12_TARGETS = {"hexagon_cycle": 4.0, "steering_nu_o": 5.0, "flux_kappa_a": 2.0,
                    "rebound_momenta": 2.0, "climbing_wheel": None}
# The integrator settings of those configs before issue 12 (their models' defaults then): the
# baseline copies keep them. Measured per config (bench/convergence.py and the settings' table
# in bench/README.md#the-lattice-studies).
BASELINE_INTEGRATOR = {
    "hexagon_cycle": {"method": "cvode_bdf", "rtol": 1e-8, "atol": 1e-10},
    "steering_nu_o": {"method": "cvode_bdf", "rtol": 1e-9, "atol": 1e-11},
    "flux_kappa_a": {"method": "cvode_bdf", "rtol": 1e-9, "atol": 1e-11},
    "rebound_momenta": {"method": "cvode_bdf", "rtol": 1e-9, "atol": 1e-11},
    "climbing_wheel": {"method": "cvode_bdf", "rtol": 1e-7, "atol": 1e-10},
}
# scripts/demo's studies, in its order (the demo's time target: 20 s on 2 threads)
DEMO_STUDIES = ["hopf_xi", "hexagon_cycle", "flux_kappa_a", "flux_theory", "rebound_momenta",
                "rebound_box", "rebound_box_lattice", "wall_geometry", "odd_ratio",
                "odd_ratio_sizes", "odd_ratio_bulk", "rayleigh_growth", "point_force_field",
                "steering_nu_o", "climbing_wheel", "climbing_terrain"]
DEMO_TARGET_S = 20.0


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


def baseline_copy(config: Path, folder: Path) -> Path:
    """The config with its integrator settings of before issue 12, beside the runs."""
    study = yaml.safe_load(config.read_text())
    study.pop("output", None)
    study.setdefault("integrator", {}).update(BASELINE_INTEGRATOR[config.stem])
    path = folder / f"{config.stem}_baseline.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def speed_table(binary: Path, folder: Path, threads: int) -> None:
    print(f"\nspeed targets, {threads} threads: wall and CPU seconds of the whole command, the "
          f"config and its baseline copy (integrator settings of before issue 12) back to back")
    print(f"{'study':<18}{'target':>7}{'wall':>8}{'CPU/thr':>9}{'base wall':>11}"
          f"{'base CPU/thr':>14}{'base/config':>13}")
    for study, target in ISSUE_12_TARGETS.items():
        config = ROOT / "configs" / f"{study}.yaml"
        row = run_study(binary, config, folder / f"{study}.h5", threads)
        base = run_study(binary, baseline_copy(config, folder), folder / f"{study}_base.h5",
                         threads)
        per_thread, base_per_thread = row["cpu_s"] / threads, base["cpu_s"] / threads
        verdict = "" if target is None else ("  met" if per_thread <= target else "  MISSED")
        print(f"{study:<18}{'-' if target is None else f'{target:.0f} s':>7}"
              f"{row['wall_s']:8.2f}{per_thread:9.2f}{base['wall_s']:11.2f}"
              f"{base_per_thread:14.2f}{base['cpu_s'] / row['cpu_s']:13.2f}{verdict}")
    total_wall = total_cpu = 0.0
    for study in DEMO_STUDIES:
        config = (box_lattice_study(folder / "demo_rebound_momenta.h5", folder)
                  if study == "rebound_box_lattice" else ROOT / "configs" / f"{study}.yaml")
        row = run_study(binary, config, folder / f"demo_{study}.h5", threads)
        total_wall += row["wall_s"]
        total_cpu += row["cpu_s"]
    verdict = "met" if total_cpu / threads <= DEMO_TARGET_S else "MISSED"
    print(f"the demo's {len(DEMO_STUDIES)} studies: wall {total_wall:.2f} s, CPU/threads "
          f"{total_cpu / threads:.2f} s, target {DEMO_TARGET_S:g} s: {verdict}")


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
    with tempfile.TemporaryDirectory(prefix="oddsweep-study-times-") as tmp:
        speed_table(binary, Path(tmp), args.threads)


if __name__ == "__main__":
    main()
