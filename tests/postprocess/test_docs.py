"""docs/models.md is the output of `oddsweep models --markdown`: generated from the models'
own parameter tables, so a change of a default, unit, bound or meaning in studies/ that is not
regenerated fails here, with the command that regenerates it."""

import subprocess

from conftest import oddsweep_binary, REPO


def test_the_model_reference_is_generated_from_the_model_tables():
    run = subprocess.run([str(oddsweep_binary()), "models", "--markdown"], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    committed = (REPO / "docs" / "models.md").read_text(encoding="utf-8")
    assert run.stdout == committed, (
        "docs/models.md is out of date: regenerate it with "
        "`build/oddsweep models --markdown > docs/models.md`")
    for model in ("odd_block", "ring_impact", "shear_box", "wall_impact"):
        assert f"\n## {model}\n" in committed
    assert "| `kappa_a` |" in committed
    # Each quantity's short label (a results file's long_name) beside its whole meaning: the
    # odd block's table (studies/odd_block.cpp).
    assert ("| `kappa_a` | 0.02 | N m/rad | (-inf, inf) | odd stiffness kappa^a | odd stiffness of "
            "the motor feedback (+: counter-clockwise, Eq. (1)); xi = kappa_a/Gamma*sqrt(I/kappa) "
            "|") in committed
    assert "| `amplitude` | rad | amplitude \\|z\\| | late-time average of \\|z\\|" in committed
