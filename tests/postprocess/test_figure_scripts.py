"""The figure scripts on a user's own study: they read files only through
postprocess/oddsweep_results.py (one recorded_jobs, one fixed_parameter; no script imports
another), and a study without what a figure needs ends with a message naming it (exit code
2), not a traceback. And the README's install line works on a machine set up by
scripts/setup: `pip install --no-build-isolation --no-deps -e .` in a virtual environment.
"""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO, run_oddsweep

FIGURES = REPO / "postprocess" / "figures"
SCRIPTS = sorted(FIGURES.glob("*.py"))
SIBLINGS = {p.stem for p in SCRIPTS}
# What the loader defines once; a script's own copy would drift from it.
LOADER_READERS = {"recorded_jobs", "fixed_parameter", "job_parameters", "geometry_tables",
                  "wall_tables", "require_observables", "parameter_values"}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_scripts_read_files_only_through_the_loader(script):
    tree = ast.parse(script.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module in SIBLINGS:
            assert node.module == "figure_common", f"{script.name} imports {node.module}"
        if isinstance(node, ast.Import):
            for alias in node.names:
                assert alias.name not in SIBLINGS - {"figure_common"}, alias.name
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            called = node.func
            if isinstance(called.value, ast.Name) and called.value.id == "h5py":
                assert called.attr != "File", f"{script.name}:{node.lineno} opens a file " \
                                              f"with h5py.File (use open_file)"
            if isinstance(called.value, ast.Name) and called.value.id == "xr":
                assert not called.attr.startswith("open"), f"{script.name}:{node.lineno}"
        if isinstance(node, ast.FunctionDef):
            assert node.name not in LOADER_READERS, f"{script.name} defines {node.name}"


ODD_BLOCK_WITHOUT_ROTATION = """\
study: my_block
model: odd_block
description: a user's sweep that stores two observables
sweep:
  xi: [0.5, 2.0]
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
integrator:
  t_end: 5.0
observables: [amplitude, regime]
output: my_block.h5
"""
HEXAGON_WITHOUT_ROTATION = """\
study: my_wheel
model: hexagon_wheel
description: a user's wheel without rotation_sense
sweep:
  kappa_a: [0.0, 0.01]
integrator:
  t_end: 0.5
observables: [amplitude, regime, motor_work, linear_growth_rate, fitted_growth_rate]
output: my_wheel.h5
"""


@pytest.mark.parametrize("script, study, needs", [
    ("hopf_xi.py", ODD_BLOCK_WITHOUT_ROTATION,
     "hopf_xi.py needs the observables rotation_sense, linear_growth_rate, fitted_growth_rate"),
    ("hexagon_cycle.py", HEXAGON_WITHOUT_ROTATION,
     "hexagon_cycle.py needs the observable rotation_sense, which study my_wheel does not "
     "store (add it to `observables:`)"),
    ("climbing_wheel.py", ODD_BLOCK_WITHOUT_ROTATION,
     "climbing_wheel.py needs the observables speed, altitude_rate, rotation_sense"),
])
def test_a_study_without_what_a_figure_needs_gets_a_message_naming_it(
        script, study, needs, tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(study)
    results = run_oddsweep(path, tmp_path / "mine.h5", threads=1)
    run = subprocess.run([sys.executable, str(FIGURES / script), str(results), "-o",
                          str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr
    assert run.stderr.startswith(f"{script}: {results}: {needs}"), run.stderr
    assert "Traceback" not in run.stderr
    assert not list(tmp_path.glob("*.png"))


def test_the_readme_install_line_works_in_a_fresh_virtual_environment(tmp_path):
    # A copy of the package, so that the editable install's egg-info lands outside the
    # checkout; the line is the README's.
    source = tmp_path / "source"
    shutil.copytree(REPO / "postprocess", source / "postprocess",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", source)
    readme = (REPO / "README.md").read_text()
    line = ("python3 -m venv --system-site-packages --without-pip venv && "
            "venv/bin/python -m pip install --no-build-isolation --no-deps -e .")
    assert line in readme
    venv = tmp_path / "venv"
    made = subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages",
                           "--without-pip", str(venv)], capture_output=True, text=True,
                          timeout=300)
    assert made.returncode == 0, made.stderr
    install = subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--no-index",
                              "--no-build-isolation", "--no-deps", "-e", "."], cwd=source,
                             capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stdout + install.stderr
    found = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import postprocess.oddsweep_results as r; print(r.__file__)"],
                           cwd="/", capture_output=True, text=True, timeout=120)
    assert found.returncode == 0, found.stderr
    assert Path(found.stdout.strip()) == source / "postprocess" / "oddsweep_results.py"
