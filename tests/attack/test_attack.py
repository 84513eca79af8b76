"""The attack of tests/attack/attack.py at a small fixed budget and seed, in every test run:
every kind of input it tries (mutated studies, outputs and links aimed at a victim file,
kill -9 and resume, damaged journals and shards, hostile Slurm options) must end in a result
or a clear error, with nothing lost and nothing written outside the named output.
`scripts/attack` runs the same attack longer, with a seed of your choice.
"""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import attack  # noqa: E402

BINARY = Path(os.environ.get("ODDSWEEP_BINARY", attack.ROOT / "build" / "oddsweep"))


@pytest.mark.parametrize("kind", sorted(attack.ATTACKS))
def test_attack_finds_nothing(kind, tmp_path, capsys):
    if not os.access(BINARY, os.X_OK):
        pytest.fail(f"no oddsweep executable at {BINARY}: set ODDSWEEP_BINARY", pytrace=False)
    code = attack.main(["--trials", "2", "--only", kind, "--binary", str(BINARY),
                        "--work", str(tmp_path)])
    report = capsys.readouterr().out
    assert code == 0, report
    assert f"{kind}" in report and " 0 findings" in report, report
