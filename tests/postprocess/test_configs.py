"""Every study in configs/ is valid and has a known-answer test.

`oddsweep validate` accepts each file (schema, parameter tables, plan), and some test file under
tests/ names it (as configs/<name>.yaml or by its file name): the brief's rule that every config
has a known-answer test, kept true as configs are added. A config whose calibration reads a
data file written by another study (configs/rebound_box_lattice.yaml) is validated with a data
file of the right columns in place."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import REPO

BINARY = Path(os.environ.get("ODDSWEEP_BINARY", REPO / "build" / "oddsweep"))
CONFIGS = sorted((REPO / "configs").glob("*.yaml"))
# Data files that a demo step writes before the study that reads them runs (scripts/demo).
GENERATED_DATA = {
    "rebound_box_lattice": ("../results/rebound_lattice_targets.csv",
                            "kappa_a_over_kappa, observable, value\n0, py_out_over_py_in, 0.4\n"),
}


def test_there_are_configs():
    assert len(CONFIGS) >= 14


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
    run = subprocess.run([str(BINARY), "validate", str(study)], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_the_config_has_a_known_answer_test(config):
    names = (f"configs/{config.name}", f'"{config.name}"', f"'{config.name}'",
             f'"{config.stem}.yaml"')
    for path in (REPO / "tests").rglob("*"):
        if path.suffix in {".py", ".cpp", ".hpp", ".sh"} and path.name != "test_configs.py":
            text = path.read_text(errors="replace")
            if any(name in text for name in names):
                return
    pytest.fail(f"no test under tests/ names {config.name}")
