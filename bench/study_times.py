"""Wall time of the paper's studies as `oddsweep run` reports them, split into calibration and
sweep, against their time targets:

    study                 target
    flux_kappa_a          whole study < 120 s, 2 cores
    rebound (3 studies)   whole study < 180 s, 2 cores (calibration, lattice sweep, box sweeps)
    odd_ratio             calibration sweep < 120 s
    steering_nu_o         impact sweep (>= 21) < 300 s

The rebound study is the chain of scripts/demo: configs/rebound_momenta.yaml (the wall damping
calibrated, then the lattice sweep), configs/rebound_box.yaml, the lattice's passive rebounds
as targets (postprocess/calibration_targets.py) and configs/rebound_box_lattice.yaml. The
seconds are those `oddsweep run` prints on stderr ("calibration ... in X s", "N jobs in Y s");
"wall" is the whole command. Every run writes into a temporary folder.

    /usr/bin/python3 bench/study_times.py [--build-dir build] [--threads 2] [--json]
"""

import argparse
import json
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


def run_study(binary: Path, study: Path, out: Path, threads: int) -> dict:
    start = time.perf_counter()
    run = subprocess.run([str(binary), "run", str(study), "-o", str(out),
                          "--threads", str(threads)], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if run.returncode != 0:
        sys.exit(f"{study}: oddsweep run failed ({run.returncode}):\n{run.stderr}")
    calibration = CALIBRATION.search(run.stderr)
    sweep = SWEEP.search(run.stderr)
    if not sweep:
        sys.exit(f"{study}: no 'N jobs in S s' line in the output of oddsweep run:\n{run.stderr}")
    return {"study": study.stem, "jobs": int(sweep.group(1)),
            "calibration_s": float(calibration.group(1)) if calibration else 0.0,
            "sweep_s": float(sweep.group(2)), "wall_s": wall}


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


if __name__ == "__main__":
    main()
