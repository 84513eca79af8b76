"""The lattice studies under each stiff integrator of the engine, side by side.

For the job shares of bench/convergence.py (`--shard 0/n` of each lattice config), at the
config's own tolerances: CVODE's BDF with KLU (the studies' method, `auto` on a stiff model)
and ARKODE's diagonally implicit ARK4(3)6L[2]SA (`arkode_dirk`, the same Newton matrix and
KLU), against a BDF reference two decades tighter. Per method: CPU seconds of the command
(user + system), steps, the worst asserted observable's deviation over its budget (as in
bench/convergence.py: a tenth of its test's tolerance), and CPU over BDF's. The measurements
behind the choice of BDF, with three more DIRK tables and the reasons an ARK IMEX split was
not built: bench/README.md, "ARKODE's implicit Runge-Kutta methods against BDF".

    /usr/bin/python3 bench/integrators.py [--build-dir build] [--threads 2]
                                          [--configs steering_nu_o,flux_kappa_a,...]
"""

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import convergence  # noqa: E402  (the job shares, the budgets, the runs)

METHODS = ("cvode_bdf", "arkode_dirk")


def main():
    args, binary = convergence.command_line(__doc__)
    print(f"stiff integrators on the lattice studies (bench/integrators.py): CPU seconds of the "
          f"command (user + system), {args.threads} threads, the config's rtol; worst asserted "
          f"observable's deviation from a BDF reference at {convergence.REFERENCE_SCALE:g} x "
          f"rtol, over its budget")
    with tempfile.TemporaryDirectory(prefix="oddsweep-integrators-") as tmp:
        folder = Path(tmp)
        for name in args.configs.split(","):
            config = convergence.ROOT / "configs" / f"{name}.yaml"
            shard = convergence.CONFIGS[name]
            rtol, atol = convergence.integrator_of(binary, config)
            reference = convergence.run_variant(
                binary, config, folder, shard, rtol * convergence.REFERENCE_SCALE,
                atol * convergence.REFERENCE_SCALE, args.threads, "cvode_bdf")
            print(f"\n{name}: jobs 0, {shard}, {2 * shard}, ... "
                  f"({int(reference['ran'].sum())} run), rtol {rtol:g}")
            print(f"  {'method':<14}{'CPU s':>8}{'steps':>10}{'worst asserted / budget':>30}"
                  f"{'CPU / BDF':>11}")
            bdf_cpu = None
            for method in METHODS:
                run = convergence.run_variant(binary, config, folder, shard, rtol, atol,
                                              args.threads, method)
                rows, _ = convergence.deviations(run, reference)
                worst, ratio = convergence.worst_asserted(name, rows)
                bdf_cpu = bdf_cpu or run["cpu"]
                print(f"  {method:<14}{run['cpu']:8.2f}{run['steps']:10d}"
                      f"{worst:>22} {ratio:7.2g}{run['cpu'] / bdf_cpu:11.1f}")


if __name__ == "__main__":
    main()
