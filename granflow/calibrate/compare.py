"""A comparison table of a calibration against the paper's values, generated from the Dataset."""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.rheology.parameters import PAPER, ParameterFunctions

#: The paper's panel estimate of p2 with its standard error (Section 2.3.3, Figure 5C).
PAPER_P2_PANEL = (0.154, 0.014)


def _pm(value, se) -> str:
    return f"{value:.4g} ± {se:.2g}" if np.isfinite(se) else f"{value:.4g}"


def _exponent(cal: xr.Dataset, name: str) -> str:
    text = _pm(float(cal[name]), float(cal[f"{name}_se"]))
    if f"{name}_boot_se" in cal:
        text += f" (runs: ± {float(cal[f'{name}_boot_se']):.2g})"
    return text


def _curve_rows(cal: xr.Dataset, name: str, paper_f, I_values) -> list[str]:
    coef, se = cal[f"{name}_coefficient"].values, cal[f"{name}_coefficient_se"].values
    exps = cal[f"{name}_exponent"].values
    paper_c = dict(zip(paper_f.exponents, paper_f.coefficients))
    rows = [f"| {name} coefficient of I^{e:g} | {_pm(c, s)} | {paper_c.get(e, float('nan')):.4g} |"
            for c, s, e in zip(coef, se, exps)]
    powers = np.asarray(I_values)[None, :] ** exps[:, None]
    ours, boot = coef @ powers, cal[f"{name}_coefficient_boot"].values @ powers
    spread = np.nanstd(boot, axis=0, ddof=1) if np.isfinite(se).all() else np.full(len(I_values), np.nan)
    rows += [f"| {name}(I = {I:g}) | {_pm(v, s)} | {float(paper_f(I)):.4g} |"
             for I, v, s in zip(I_values, ours, spread)]
    return rows


def comparison_table(cal: xr.Dataset, paper: ParameterFunctions = PAPER,
                     I_values=(1e-3, 1e-2, 1e-1)) -> str:
    """Markdown table of our p1, p2, f1, f2, f3 beside the paper's (Section 2.3).

    Parameters
    ----------
    cal : xarray.Dataset
        Output of :func:`granflow.calibrate.calibrate`.
    paper : ParameterFunctions
        The reference (the paper's fits by default).
    I_values : sequence of float
        Inertial numbers at which the master curves are compared as values, which is more telling
        than coefficient by coefficient (the terms of a sum of powers trade off).

    Returns
    -------
    str
        Errors are OLS standard errors for the exponents (with the bootstrap-over-runs error in
        brackets where computed) and bootstrap-over-runs standard deviations for the master
        curves.
    """
    rows = ["| quantity | granflow | Kim & Kamrin 2023 |", "|---|---|---|"]
    for k, paper_p in ((1, paper.p1), (2, paper.p2)):
        panel_ref = _pm(*PAPER_P2_PANEL) if k == 2 else "not reported"
        panel, overall = (_exponent(cal, f"p{k}_{method}") for method in ("panel", "global"))
        rows += [f"| p{k}, panel method | {panel} | {panel_ref} |",
                 f"| p{k}, global fit | {overall} | not reported |",
                 f"| p{k} used with f{k} | {float(cal[f'p{k}']):.4g} | {paper_p:.4g} |"]
    for name, f in (("f1", paper.f1), ("f2", paper.f2), ("f3", paper.f3)):
        rows += _curve_rows(cal, name, f, I_values)
    runs = int((cal["run_points_used"] > 0).sum())
    rows.append(f"| runs / points used | {runs} / {cal.attrs.get('points_used', '?')} | |")
    return "\n".join(rows) + "\n"
