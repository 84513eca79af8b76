"""The odd ratio's bulk limit end to end: configs/odd_ratio_sizes.yaml (self-similar walls,
exact tangents) and configs/odd_ratio_bulk.yaml (the periodic cell) through `oddsweep run`,
and their convergence figure (postprocess/figures/odd_ratio_bulk.py).

Known answers: the sliding walls' cubic slope c1 falls monotonically from the 5 x 10 wall's
0.6208 towards the bulk's 0.5765 (the paper's 0.58 lies between the bulk and the largest wall),
their nu falls and their E rises towards the bulk's; the bulk's B = k/(2 sqrt 3) for every
kappa_a (a dilation bends no hinge), its response is isotropic to rounding and K_o = K^o; the
sizes file's walls are 5 x 10 .. 23 x 46 (the figure reads them from the derived
expressions)."""

import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import REPO, run_config

FIGURES = REPO / "postprocess" / "figures"
sys.path.insert(0, str(FIGURES))
from odd_ratio import odd_cubic  # noqa: E402
from odd_ratio_bulk import convergence, table_lines  # noqa: E402


@pytest.fixture(scope="module")
def sizes(tmp_path_factory):
    return run_config(tmp_path_factory, "odd_ratio_sizes")


@pytest.fixture(scope="module")
def bulk(tmp_path_factory):
    return run_config(tmp_path_factory, "odd_ratio_bulk")


def test_the_bulk_has_its_closed_forms(bulk):
    with h5py.File(bulk, "r") as f:
        assert (f["status"][...] == 0).all()
        np.testing.assert_allclose(f["bulk_modulus"][...], 1e5 / (2 * np.sqrt(3)), rtol=1e-9)
        assert (f["anisotropy"][...] < 1e-13).all()
        np.testing.assert_allclose(f["K_o"][...], f["odd_shear_modulus"][...], rtol=1e-9,
                                   atol=1e-10)  # rounding at kappa_a = 0
        nu_o = f["nu_o"][...]
        np.testing.assert_allclose(nu_o, -nu_o[::-1], rtol=0, atol=1e-12)
        assert abs(nu_o[20]) < 1e-12 and f["kappa_ratio"][20] == 0


def test_the_walls_approach_the_bulk(sizes, bulk):
    with h5py.File(sizes, "r") as s, h5py.File(bulk, "r") as b:
        assert (s["status"][...] == 0).all()
        c = convergence(s, b)
    assert list(c["rows"]) == [5, 11, 17, 23] and list(c["columns"]) == [10, 22, 34, 46]
    assert abs(c["c1"][0] - 0.6208) < 2e-4 and abs(c["bulk"]["c1"] - 0.5765) < 2e-4
    gaps = c["c1"] - c["bulk"]["c1"]
    assert (gaps > 0).all() and (np.diff(gaps) < 0).all()
    assert c["bulk"]["c1"] < 0.58 < c["c1"][-1]  # the paper's slope: between bulk and 23 x 46
    assert (np.diff(c["nu"]) < 0).all() and (c["nu"] > c["bulk"]["nu"]).all()
    assert (np.diff(c["E"]) > 0).all() and (c["E"] < c["bulk"]["E"]).all()
    # The clamped walls' K^o lies between the bulk's two lateral limits.
    assert (c["K_o"] > c["bulk"]["K_o"]).all() and (c["K_o"] < c["bulk"]["K_o_free"]).all()
    assert len(table_lines(c)) == 7


def test_the_figure_draws_the_convergence(sizes, bulk, tmp_path):
    run = subprocess.run(["/usr/bin/python3", str(FIGURES / "odd_ratio_bulk.py"), str(sizes),
                          str(bulk), "-o", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    png = tmp_path / "odd_ratio_sizes_convergence.png"
    assert run.stdout.strip() == str(png) and png.stat().st_size > 30_000


def documented_wall_table():
    """The rows of the table of docs/physics/odd-wall.md#walls-of-growing-size: per wall
    (rows, columns) or "bulk", the printed cells."""
    text = (REPO / "docs" / "physics" / "odd-wall.md").read_text(encoding="utf-8")
    header = "| wall | c1 (nu^o) | c3 (nu^o) | nu (r = 0) | E (N/m, r = 0) |"
    assert text.count(header) == 1
    rows = {}
    for line in text.split(header)[1].splitlines()[2:]:
        if not line.startswith("|"):
            break
        cells = [cell.replace("*", "").strip() for cell in line.strip().strip("|").split("|")]
        name = cells[0].split(" (")[0]
        if name == "paper":
            continue
        key = "bulk" if name == "bulk" else tuple(int(x) for x in name.split(" x "))
        rows[key] = cells[1:]
    return rows


def test_the_documented_wall_table_is_the_sweeps(sizes, bulk):
    """Every cell of the walls' table in the docs is this run's, to its printed digits."""
    with h5py.File(sizes, "r") as s, h5py.File(bulk, "r") as b:
        c = convergence(s, b)
    rows = documented_wall_table()
    assert sorted(k for k in rows if k != "bulk") == list(zip(c["rows"], c["columns"]))
    for i, wall in enumerate(zip(c["rows"], c["columns"])):
        printed = [f"{c['c1'][i]:.4f}", f"{c['c3'][i]:.4f}", f"{c['nu'][i]:.5f}",
                   f"{c['E'][i]:.2f}", f"{c['K_o'][i]:.2f}"]
        assert rows[tuple(int(x) for x in wall)] == printed, wall
    bulk_row = c["bulk"]
    assert rows["bulk"][:4] == [f"{bulk_row['c1']:.4f}", f"{bulk_row['c3']:.4f}",
                                f"{bulk_row['nu']:.5f}", f"{bulk_row['E']:.2f}"]
    assert rows["bulk"][4].startswith(f"{bulk_row['K_o']:.2f} (u_xx = 0) / "
                                      f"{bulk_row['K_o_free']:.2f} (sigma_xx = 0)")
    # the clamped walls' tangents K^o / r at r = 0.2 (the text under the table, the header of
    # configs/odd_ratio_sizes.yaml)
    with h5py.File(sizes, "r") as s:
        r = s["kappa_ratio"][...]
        tangent = s["K_o_linear"][:, int(np.argmin(np.abs(r - 0.2)))] / 0.2
    assert (round(tangent.min(), 1), round(tangent.max(), 1)) == (25.1, 28.5)


def test_the_walls_nearest_the_papers_fit(tmp_path, oddsweep_run):
    """docs/physics/odd-wall.md#the-papers-value: the cubic fits of walls of 1-7 rows and 6-13
    columns (exact tangents) nearest the paper's 0.58 r - 0.03 r^3, and the walls named there."""
    study = tmp_path / "scan.yaml"
    study.write_text(
        "study: scan\nmodel: odd_ratio\nparameters:\n  kappa: 48.0e-3\n  tau_max: 12.0e-3\n"
        "  bond_stiffness: 1.0e5\n  tangent_only: 1\nsweep:\n  rows: [1, 2, 3, 4, 5, 6, 7]\n"
        "  columns: [6, 7, 8, 9, 10, 11, 12, 13]\n  kappa_ratio: {linspace: [-1, 1, 11]}\n"
        "derived:\n  kappa_a: \"kappa_ratio * kappa\"\noutput: scan.h5\n")
    with h5py.File(oddsweep_run(study, tmp_path / "scan.h5", threads=2), "r") as f:
        assert (f["status"][...] == 0).all()
        r, nu_o = f["kappa_ratio"][...], f["nu_o_linear"][...]
        walls = [(int(a), int(b)) for a in f["rows"][...] for b in f["columns"][...]]
    fits = {wall: odd_cubic(r, nu_o.reshape(len(walls), -1)[k])[:2]
            for k, wall in enumerate(walls)}
    nearest = sorted(walls, key=lambda w: abs(fits[w][0] - 0.58) + abs(fits[w][1] + 0.03))
    assert nearest[:6] == [(6, 13), (4, 13), (6, 10), (4, 11), (4, 10), (6, 7)]
    documented = {(6, 13): (0.5913, -0.0253), (4, 13): (0.5871, -0.0412),
                  (6, 10): (0.5965, -0.0270), (4, 11): (0.5639, -0.0377),
                  (4, 10): (0.5908, -0.0441), (6, 7): (0.6068, -0.0300),
                  (2, 9): (0.5285, -0.0934), (3, 6): (0.5257, -0.0103),
                  (5, 10): (0.6208, -0.0156)}
    for wall, (c1, c3) in documented.items():
        assert (round(fits[wall][0], 4), round(fits[wall][1], 4)) == (c1, c3), wall
    # The small-r slopes nu^o / r at r = 0.01 of the same walls (docs/physics/odd-wall.md
    # #odd-ratio and #bulk-limit, configs/odd_ratio_sizes.yaml's header).
    slopes_study = tmp_path / "slopes.yaml"
    slopes_study.write_text(study.read_text().replace("{linspace: [-1, 1, 11]}", "[0.01]")
                            .replace("scan", "slopes"))
    with h5py.File(oddsweep_run(slopes_study, tmp_path / "slopes.h5", threads=2), "r") as f:
        slope = f["nu_o_linear"][...][:, :, 0] / 0.01  # rows 1..7 x columns 6..13
    assert (round(slope[4].min(), 2), round(slope[4].max(), 2)) == (0.51, 0.64)  # 5 rows
    assert [round(s, 2) for s in slope[4, 3:6]] == [0.53, 0.62, 0.53]  # 9, 10, 11 columns
    assert (round(slope[2:].min(), 2), round(slope[2:].max(), 2)) == (0.50, 0.66)  # 3-7 rows
