"""Where the catalog, the outputs and the style are, the command line every script shares, and
deterministic saving.

Every figure reads the catalog only (:mod:`data`); nothing here invents data.  A script ends
with exit status 0 when it drew its figure or skipped it (:class:`Skip`: no file), and with 2
when the catalog lacks what it cannot go without (:class:`MissingData`, whose message names the
command that makes it) or is inconsistent (:class:`granflow.catalog.CatalogError`).

Byte-reproducible output: PNG without the ``Software`` tag, PDF without creation date and
producer strings (``SOURCE_DATE_EPOCH`` is honoured by matplotlib as well), DejaVu fonts that ship
with matplotlib, and no timestamps drawn into the figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from granflow.catalog import CATALOG_DIR, CatalogError
from granflow.io import replaced_atomically

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CATALOG = CATALOG_DIR
OUT = HERE / "out"
STYLE = HERE / "granflow.mplstyle"


class Skip(Exception):
    """The figure is not drawn (no file, exit status 0); the message says why."""


class MissingData(Exception):
    """The catalog lacks data the script cannot go without; the message names the command that
    makes it (exit status 2)."""


def setup() -> None:
    """Agg backend (set at import) and the project style."""
    plt.style.use(str(STYLE))


def parse_args(doc: str, argv=None) -> argparse.Namespace:
    """``--out DIR`` (default ``paper_figures/out``) and ``--catalog DIR`` (the project's)."""
    ap = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help="output folder")
    ap.add_argument("--catalog", type=Path, default=CATALOG, help="catalog folder")
    return ap.parse_args(argv)


def log(name: str, message: str) -> None:
    print(f"{name}: {message}", file=sys.stderr)


def save(fig, out: Path, name: str) -> list[Path]:
    """Write ``<out>/<name>.png`` and ``.pdf`` deterministically, each atomically (a killed
    script leaves the previous file or none, never half of one); close the figure."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png, pdf = out / f"{name}.png", out / f"{name}.pdf"
    try:
        with replaced_atomically(png) as tmp:
            fig.savefig(tmp, metadata={"Software": None})
        with replaced_atomically(pdf) as tmp:
            fig.savefig(tmp, metadata={"Creator": None, "Producer": None, "CreationDate": None})
    finally:
        plt.close(fig)
    return [png, pdf]


def skip(name: str, reason: str) -> int:
    """Log why a figure is not drawn (no file is written); exit status 0."""
    log(name, f"skipped, {reason}")
    return 0


def run_script(doc: str, argv, name: str, write) -> int:
    """Parse the command line and call ``write(args)``; the exit status (see the module doc).

    Parameters
    ----------
    doc : str
        The script's docstring (its first line is the ``--help`` description).
    argv : list of str or None
        Command-line arguments (``None``: ``sys.argv``).
    name : str
        The script's name, for the messages on stderr.
    write : callable
        ``write(args)``: reads ``args.catalog``, writes into ``args.out``.

    Returns
    -------
    int
        0 when written or skipped, 2 when the catalog lacks data or is inconsistent.
    """
    args = parse_args(doc, argv)
    try:
        write(args)
    except Skip as exc:
        return skip(name, str(exc))
    except (MissingData, CatalogError) as exc:
        log(name, f"error: {exc}")
        return 2
    return 0


def run_figure(doc: str, argv, name: str, draw, inputs=None) -> int:
    """Run one figure script: apply the style and save the figure ``draw`` returns.

    Parameters
    ----------
    doc, argv, name
        As for :func:`run_script`; the files written are ``<out>/<name>.png`` and ``.pdf``.
    draw : callable
        ``draw(*inputs(catalog_dir)) -> matplotlib.figure.Figure``.
    inputs : callable, optional
        What ``draw`` takes, read from the catalog folder (it raises :class:`Skip` when the
        figure is not to be drawn); default ``(catalog_dir,)``.

    Returns
    -------
    int
        The exit status of :func:`run_script`.
    """
    def write(args):
        got = (args.catalog,) if inputs is None else inputs(args.catalog)
        setup()
        save(draw(*got), args.out, name)

    return run_script(doc, argv, name, write)
