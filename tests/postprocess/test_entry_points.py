"""Every Python entry point runs as a file from any working directory, without PYTHONPATH.

The demo calls them as ``/usr/bin/python3 postprocess/...py``: Python then puts the script's
own folder, not the repository, on sys.path, so an import of the ``postprocess`` package must
find it by itself. Each script's ``--help`` is run from ``/`` with an environment holding
only PATH, as on a fresh machine.
"""

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ENTRY_POINTS = sorted([REPO / "postprocess" / "calibration_targets.py"] +
                      [p for p in (REPO / "postprocess" / "figures").glob("*.py")
                       if p.name != "figure_common.py"])


def test_every_figure_script_is_listed():
    assert len(ENTRY_POINTS) == 16, [p.name for p in ENTRY_POINTS]


@pytest.mark.parametrize("script", ENTRY_POINTS, ids=lambda p: p.name)
def test_help_from_root_with_a_clean_environment(script):
    run = subprocess.run([sys.executable, str(script), "--help"], cwd="/",
                         env={"PATH": "/usr/bin:/bin"}, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert "usage:" in run.stdout
