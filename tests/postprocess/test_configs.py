"""Every study in configs/ is valid, warns of nothing and has a known-answer test.

`oddsweep validate` accepts each file (schema, parameter tables, plan) without a warning, and
some test file under tests/ names it (as configs/<name>.yaml or by its file name): the brief's
rule that every config has a known-answer test, kept true as configs are added. A config whose
calibration reads a data file written by another study (configs/rebound_box_lattice.yaml) is
validated with a data file of the right columns in place."""

import re
import shutil
from pathlib import Path
import subprocess

import pytest

from conftest import oddsweep_binary, REPO
from postprocess.calibration_targets import BOX_LATTICE_DATA

CONFIGS = sorted((REPO / "configs").glob("*.yaml"))
# Data files that a demo step writes before the study that reads them runs (scripts/demo).
GENERATED_DATA = {
    "rebound_box_lattice": (BOX_LATTICE_DATA,
                            "kappa_a_over_kappa, observable, value\n0, py_out_over_py_in, 0.4\n"),
}


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_the_config_validates(config, tmp_path):
    study = config
    if config.stem in GENERATED_DATA:
        relative, text = GENERATED_DATA[config.stem]
        assert f"data: {relative}" in config.read_text()
        study = tmp_path / "configs" / config.name
        study.parent.mkdir()
        shutil.copy(config, study)
        data = (study.parent / relative).resolve()
        data.parent.mkdir(parents=True, exist_ok=True)
        data.write_text(text)
    run = subprocess.run([str(oddsweep_binary()), "validate", str(study)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    # A config warns of nothing (engine/study/warnings.hpp: a t_end shorter than a window).
    assert "warning" not in run.stderr, run.stderr


def code_of(path: Path) -> str:
    """A test file's code without its comments (and, for Python, its docstrings): a config
    named only in prose is not tested."""
    text = path.read_text(errors="replace")
    if path.suffix == ".py":
        text = re.sub(r'"""(?:.|\n)*?"""', "", text)
    marker = "#" if path.suffix in {".py", ".sh"} else "//"
    return "\n".join(line for line in text.splitlines()
                     if not line.strip().startswith(marker))


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_the_config_is_run_by_a_test(config):
    names = (f"configs/{config.name}", f'"{config.name}"', f"'{config.name}'",
             f'run_config(tmp_path_factory, "{config.stem}")')
    for path in (REPO / "tests").rglob("*"):
        if path.suffix in {".py", ".cpp", ".hpp", ".sh"} and path.name != "test_configs.py":
            if any(name in code_of(path) for name in names):
                return
    pytest.fail(f"no test under tests/ names {config.name} in its code")


# Each former name of a quantity that now has one name in every model (studies/register.cpp),
# in a model that has the quantity, wherever a study names a parameter.
FORMER_NAMES = [
    ("hexagon_wheel", "parameters", "k", "bond_stiffness"),
    ("climbing_wheel", "parameters", "m", "vertex_mass"),
    ("chain_dispersion", "parameters", "m", "vertex_mass"),
    ("ring_impact", "sweep", "wall_damping", "contact_damping"),
    ("ring_impact", "derived", "wall_friction", "friction"),
    ("ring_impact", "parameters", "wall_slip_velocity", "slip_velocity"),
]


@pytest.mark.parametrize("model,block,former,current", FORMER_NAMES)
def test_a_former_parameter_name_is_refused_naming_the_current_one(model, block, former, current,
                                                                   tmp_path):
    value = {"parameters": "0.5", "sweep": "[0.5, 1.0]", "derived": '"0.5"'}[block]
    study = tmp_path / "renamed.yaml"
    study.write_text(f"study: renamed\nmodel: {model}\n{block}:\n  {former}: {value}\n")
    result = subprocess.run([str(oddsweep_binary()), "validate", str(study)],
                            capture_output=True, text=True)
    assert result.returncode == 2, result.stderr
    assert (f"{study}:4:3: {block}.{former}: is now called '{current}' in model '{model}' "
            "(one quantity has one name in every model): rename it") in result.stderr
