"""What every figure script of this folder shares: the Agg backend, the command line (results
files, then ``-o/--output``), the names of the PNGs (``<output>/<study>_<suffix>.png``) and how
a figure is written (150 dpi, then closed).

The scripts are run as files (``/usr/bin/python3 postprocess/figures/x.py ...``), so their
folder is on sys.path and ``import figure_common`` finds this module, from any working
directory; it finds the ``postprocess`` package installed or, failing that, in the checkout. A
script imports it before ``matplotlib.pyplot``: importing it chooses the backend.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend is chosen first)

try:  # installed (`pip install -e .` in a virtual environment), or already on sys.path
    from postprocess.oddsweep_results import axes_of  # noqa: E402,F401  (re-exported)
except ModuleNotFoundError:  # run from a checkout: the package is two folders up
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from postprocess.oddsweep_results import axes_of  # noqa: E402,F401  (re-exported)

DPI = 150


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
