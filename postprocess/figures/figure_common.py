"""What every figure script of this folder shares: the Agg backend, the command line (results
files, then ``-o/--output``), the names of the PNGs (``<output>/<study>_<suffix>.png``) and how
a figure is written (150 dpi, then closed).

The scripts are run as files (``/usr/bin/python3 postprocess/figures/x.py ...``), so their
folder is on sys.path and ``import figure_common`` finds this module, from any working
directory; it finds the ``postprocess`` package installed or, failing that, in the checkout. A
script imports it before ``matplotlib.pyplot``: importing it chooses the backend. Scripts read
files only through ``postprocess.oddsweep_results`` and import no other script: what two of
them share is here. A script's ``main`` runs under :func:`run`, so that a user's study without
an observable, a fixed parameter or recorded series a figure needs ends with a message that
names it (exit code 2), not a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend is chosen first)

try:  # installed (`pip install -e .` in a virtual environment), or already on sys.path
    import postprocess.oddsweep_results  # noqa: E402,F401
except ModuleNotFoundError:  # run from a checkout: the package is two folders up
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from postprocess.oddsweep_results import (  # noqa: E402  (the scripts' one reader of files)
    MissingData, open_file, parameter_values)

DPI = 150

# The odd ratio of the honeycomb wall against kappa^a/kappa, nu^o = c1 r + c3 r^3: the paper's
# calibration (Fig. 4, Extended Data), which odd_ratio and odd_ratio_bulk draw beside the fit.
PAPER_C1, PAPER_C3 = 0.58, -0.03

HANDEDNESS_CAPTION = (
    r"Box: $\theta = -\arctan(8\pi\kappa^a/N\kappa)$, the ring's handedness: $p_x$ has the "
    r"sign of $\kappa^a$. Near $\kappa^a = 0$ the box's $p_x/p_{y,in} = \Sigma\pi^2|\theta|^3/8$"
    " is cubic:\nits floor is frictionless and the first-order push of its odd stiffness "
    "averages out over the contact;\nthe lattice's $p_x$ is linear, carried by the wall's "
    "friction on the travelling wave.")


# How the figures write a parameter's name: one notation for the odd stiffness everywhere.
SYMBOLS = {"kappa_a": r"$\kappa^a$", "kappa": r"$\kappa$", "Gamma": r"$\Gamma$",
           "xi": r"$\xi$"}


def symbol(name: str) -> str:
    """A parameter's name as the figures write it (its TeX symbol where it has one)."""
    return SYMBOLS.get(name, name)


def run(main: Callable[[], Any]) -> None:
    """Runs a script's main(); a results file that lacks what the figures need (MissingData)
    ends it with that message, naming the file and what to add to the study, and exit code 2."""
    try:
        main()
    except MissingData as missing:
        print(f"{Path(sys.argv[0]).name}: {missing}", file=sys.stderr)
        sys.exit(2)


def missing(path: Any, what: str) -> MissingData:
    """The error of a figure whose input lacks `what` (a sentence naming it and the fix)."""
    return MissingData(f"{path}: {what}")


def odd_cubic(ratio: np.ndarray, nu_o: np.ndarray) -> tuple[float, float, float]:
    """Least-squares c1, c3 of nu^o = c1 r + c3 r^3 and the rms residual."""
    ratio, nu_o = np.asarray(ratio, float).ravel(), np.asarray(nu_o, float).ravel()
    keep = np.isfinite(ratio) & np.isfinite(nu_o)
    basis = np.column_stack([ratio[keep], ratio[keep] ** 3])
    (c1, c3), *_ = np.linalg.lstsq(basis, nu_o[keep], rcond=None)
    rms = float(np.sqrt(np.mean((basis @ np.array([c1, c3]) - nu_o[keep]) ** 2)))
    return float(c1), float(c3), rms


def kappa_ratio(f: Any) -> np.ndarray:
    """kappa_a / kappa at every job of a sweep over one axis (kappa_a swept or derived, kappa
    fixed or swept): the abscissa of the wall's and the box's figures."""
    axes = str(f.attrs["axes"]).split()
    if len(axes) != 1:
        raise missing(f.filename, f"expected a sweep over one axis, got {axes or 'none'}")
    return (parameter_values(f, "kappa_a") / parameter_values(f, "kappa")).ravel()


def calibration_fit(path: str) -> tuple[float, float, float]:
    """c1, c3 and the rms residual of the cubic fit to a results file of the odd_ratio model."""
    with open_file(path) as f:
        if str(f.attrs.get("model", "")) != "odd_ratio":
            raise missing(path, "not a results file of the odd_ratio model")
        if "nu_o" not in f:
            raise missing(path, "the calibration needs the observable nu_o (add it to "
                                "`observables:`)")
        return odd_cubic(kappa_ratio(f), f["nu_o"][...])


def rewrite_block(doc: str, begin_mark: str, end_mark: str, block: str) -> None:
    """Replaces the generated block of the page `doc` (from its line `begin_mark` through
    `end_mark`) by `block`, which opens and closes with the same marks."""
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    begin, end = text.index(begin_mark), text.index(end_mark) + len(end_mark)
    with open(doc, "w", encoding="utf-8") as f:
        f.write(text[:begin] + block + text[end:])


def caption(fig: matplotlib.figure.Figure, text: str) -> None:
    """Lays `fig` out above a band for `text` and writes it there (then save the figure with
    tight_layout=False, which would undo the band)."""
    band = 0.03 * (text.count("\n") + 1) + 0.01
    fig.tight_layout(rect=(0, band, 1, 1))
    fig.text(0.5, 0.01, text, ha="center", va="bottom", fontsize="x-small")


def figure_parser(doc: str, inputs: Sequence[tuple[str, str]],
                  output_help: str = "directory for the PNGs") -> argparse.ArgumentParser:
    """The command line of a figure script: described by the first paragraph of its docstring
    `doc`, the positional results files `inputs` as (name, help), then -o/--output (the folder
    of the PNGs, default the current one). The script adds its own options after these."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    for name, help_text in inputs:
        parser.add_argument(name, help=help_text)
    parser.add_argument("-o", "--output", default=".", help=output_help)
    return parser


def parse_arguments(parser: argparse.ArgumentParser,
                    argv: list[str] | None) -> argparse.Namespace:
    """parser.parse_args(argv), with the output folder created (parents too) if missing."""
    args = parser.parse_args(argv)
    os.makedirs(args.output, exist_ok=True)
    return args


def png_path(output: str, study: Any, suffix: str) -> str:
    """<output>/<study>_<suffix>.png: the name of every PNG the scripts write."""
    return os.path.join(output, f"{study}_{suffix}.png")


def save(fig: matplotlib.figure.Figure, path: str, tight_layout: bool = True) -> None:
    """Writes `fig` to `path` at DPI and closes it; tight_layout first, unless the figure
    places its colour bars or super-title itself (tight_layout=False)."""
    if tight_layout:
        fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def write_figure(draw: Callable[..., Any], output: str, study: Any, suffix: str,
                 *inputs: Any) -> Any:
    """draw(*inputs, path) with path = png_path(output, study, suffix), then prints path;
    returns what draw returns."""
    path = png_path(output, study, suffix)
    result = draw(*inputs, path)
    print(path)
    return result
