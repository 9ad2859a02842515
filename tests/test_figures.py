"""The figure scripts of paper_figures/ against a small SYNTHETIC catalog (tests/datasets).

Every script runs and writes its PNG and PDF; the solver figures skip cleanly (exit 0, no file)
on a catalog without solver entries and the others draw placeholders on an empty catalog; one
figure is byte-identical across two processes; three are compared with stored baselines
(RMS pixel difference).  Regenerate the baselines, after checking the new images by eye, with
``GRANFLOW_UPDATE_BASELINES=1 python -m pytest tests/test_figures.py -k baseline``.
"""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from datasets import build_catalog

ROOT = Path(__file__).resolve().parent.parent
FIGDIR = ROOT / "paper_figures"
BASELINES = Path(__file__).resolve().parent / "baseline_images"
SCRIPTS = sorted(p.stem for p in FIGDIR.glob("fig*_*.py"))
SOLVER_FIGS = ("fig11_transverse_velocity", "fig12_vx_and_I", "fig13_pressure_normal_stress",
               "fig14_shear_stress_ratios", "figS1_transverse_variants")
BASELINE_FIGS = ("fig02_planar_geometries", "fig03_stress_ratios", "fig05_mu2")
#: RMS difference (0-255 grey levels) allowed against a baseline.
RMS_TOLERANCE = 2.0


def script(name: str):
    if str(FIGDIR) not in sys.path:
        sys.path.insert(0, str(FIGDIR))
    return importlib.import_module(name)


@pytest.fixture(scope="module")
def synthetic_catalog(tmp_path_factory):
    base = tmp_path_factory.mktemp("figures")
    return build_catalog(base / "catalog", base / "scratch")


@pytest.fixture(scope="module")
def rendered(synthetic_catalog, tmp_path_factory):
    """Every figure and the report rendered once from the synthetic catalog."""
    out = tmp_path_factory.mktemp("out")
    codes = {name: script(name).main(["--out", str(out), "--catalog", str(synthetic_catalog)])
             for name in SCRIPTS}
    codes["report"] = script("report").main(["--out", str(out), "--catalog", str(synthetic_catalog)])
    return out, codes


def test_there_is_a_script_per_paper_figure():
    numbers = sorted({int(n[3:5]) for n in SCRIPTS if n[3:5].isdigit()})
    assert numbers == list(range(1, 15))


@pytest.mark.parametrize("name", SCRIPTS)
def test_every_figure_writes_png_and_pdf(rendered, name):
    out, codes = rendered
    assert codes[name] == 0
    for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF")):
        path = out / f"{name}.{ext}"
        assert path.exists(), f"{name} wrote no {ext}"
        assert path.read_bytes()[:4] == magic


def test_report_states_the_comparisons(rendered):
    out, codes = rendered
    assert codes["report"] == 0
    text = (out / "REPORT.md").read_text()
    for needle in ("p2, panel", "0.154 ± 0.014", "| f1 |", "| f3 |", "sigma_yy/sigma_zz for I < 0.1",
                   "sign of N2", "| 0.60 |", "mu2_zero", "missing: 0.50, 0.55",
                   "in units of the DEM's uncertainty", "| 0.60 | sigma_xz |",
                   "against raw and smoothed DEM", "## Box size (DEM)",
                   "## The free surface: h(y) predicted"):
        assert needle in text, needle
    # the synthetic runs are planted with p2 = 0.15: the report carries the fitted value
    p2_row = next(line for line in text.splitlines() if line.startswith("| p2, panel |"))
    assert abs(float(p2_row.split("|")[2].split("±")[0]) - 0.15) < 0.01


def test_empty_catalog_skips_solver_figures_and_marks_the_rest(tmp_path, capsys):
    empty = tmp_path / "catalog"
    empty.mkdir()
    out = tmp_path / "out"
    for name in SOLVER_FIGS:
        assert script(name).main(["--out", str(out), "--catalog", str(empty)]) == 0
        assert not (out / f"{name}.png").exists() and not (out / f"{name}.pdf").exists()
    assert "no solver entry" in capsys.readouterr().err
    for name in ("fig01_chute_velocity", "fig02_planar_geometries", "fig04_mu1"):
        assert script(name).main(["--out", str(out), "--catalog", str(empty)]) == 0
        assert (out / f"{name}.png").exists()
    assert script("report").main(["--out", str(out), "--catalog", str(empty)]) == 0
    assert "no solver entry" in (out / "REPORT.md").read_text()


def test_same_bytes_from_another_process(rendered, synthetic_catalog, tmp_path):
    out, _ = rendered
    name = "fig04_mu1"
    env = {**os.environ, "SOURCE_DATE_EPOCH": "0"}
    subprocess.run([sys.executable, str(FIGDIR / f"{name}.py"), "--out", str(tmp_path),
                    "--catalog", str(synthetic_catalog)], check=True, env=env, cwd=FIGDIR)
    for ext in ("png", "pdf"):
        assert (tmp_path / f"{name}.{ext}").read_bytes() == (out / f"{name}.{ext}").read_bytes(), ext


def _rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((255.0 * (a.astype(float) - b.astype(float))) ** 2)))


@pytest.mark.parametrize("name", BASELINE_FIGS)
def test_baseline_image(rendered, name):
    import matplotlib.image as mpimg

    out, _ = rendered
    new = out / f"{name}.png"
    ref = BASELINES / f"{name}.png"
    if os.environ.get("GRANFLOW_UPDATE_BASELINES"):
        BASELINES.mkdir(exist_ok=True)
        shutil.copyfile(new, ref)
    assert ref.exists(), f"no baseline {ref}; see the module docstring"
    a, b = mpimg.imread(new), mpimg.imread(ref)
    assert a.shape == b.shape, f"{name}: size {a.shape} differs from the baseline's {b.shape}"
    assert _rms(a, b) <= RMS_TOLERANCE, f"{name}: RMS difference {_rms(a, b):.2f} > {RMS_TOLERANCE}"


def test_solver_figures_read_real_solver_output(tmp_path):
    """The solver figures and the report on an entry written by granflow.solver.api.solve."""
    pytest.importorskip("granflow.solver.problems.synthetic_chute")
    from datasets import solver_contract_catalog

    root = solver_contract_catalog(tmp_path / "catalog", tmp_path / "scratch")
    out = tmp_path / "out"
    for name in ("fig11_transverse_velocity", "fig13_pressure_normal_stress"):
        assert script(name).main(["--out", str(out), "--catalog", str(root)]) == 0
        assert (out / f"{name}.png").exists(), name
    assert script("report").main(["--out", str(out), "--catalog", str(root)]) == 0
    row = next(line for line in (out / "REPORT.md").read_text().splitlines()
               if line.startswith("| 0.60 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert all(c != "n/a" for c in cells[1:6]), row  # every metric read from dem_metrics


def one_planar_run_catalog(tmp_path) -> Path:
    """A catalog of one planar run, far from every I* panel, and no calibration."""
    from datasets import planar_run, synthetic_run

    from granflow import catalog
    from granflow.io import write_netcdf

    root = tmp_path / "catalog"
    root.mkdir()
    ds = planar_run("synthetic_simple_shear", synthetic_run("simple_shear", (-1.3, -1.0), 1.0), 0)
    catalog.add(write_netcdf(ds, tmp_path / "run.nc"), name="synthetic_simple_shear", root=root)
    return root


def test_planar_fields_without_a_calibration_fail_naming_the_command(tmp_path, capsys):
    """The figures never calibrate on their own: planar fields without a calibration entry end
    the figure and the report with exit status 2 and the command that makes one."""
    root = one_planar_run_catalog(tmp_path)
    out = tmp_path / "out"
    for name in ("fig04_mu1", "report"):
        assert script(name).main(["--out", str(out), "--catalog", str(root)]) == 2
        assert "granflow calibrate --register" in capsys.readouterr().err
    assert not out.exists()


def test_two_solver_entries_for_one_case_are_refused_naming_both(synthetic_catalog, tmp_path,
                                                                capsys):
    from datasets import solver_dataset

    from granflow import catalog
    from granflow.io import write_netcdf

    root = tmp_path / "catalog"
    shutil.copytree(synthetic_catalog, root)
    twin = write_netcdf(solver_dataset("second_order", 0.60), tmp_path / "twin.nc")
    catalog.add(twin, kind="solver", name="another_solver_second_order", root=root)
    out = tmp_path / "out"
    assert script("fig13_pressure_normal_stress").main(
        ["--out", str(out), "--catalog", str(root)]) == 2
    err = capsys.readouterr().err
    assert "'another_solver_second_order'" in err and "'synthetic_solver_second_order_t0.60'" in err
    assert not out.exists()


def test_a_changed_entry_file_is_refused_naming_the_entry(synthetic_catalog, tmp_path, capsys):
    """The readers check each file's size against the index (a truncated or replaced file)."""
    from granflow import catalog

    root = tmp_path / "catalog"
    shutil.copytree(synthetic_catalog, root)
    entry = catalog.load_index(root)["synthetic_solver_mu2_zero_t0.60"]
    with open(root / entry.file, "ab") as fh:
        fh.write(b"\0")
    out = tmp_path / "out"
    assert script("figS1_transverse_variants").main(
        ["--out", str(out), "--catalog", str(root)]) == 2
    assert "synthetic_solver_mu2_zero_t0.60" in capsys.readouterr().err
    assert not out.exists()


def test_one_run_far_from_the_panels_leaves_the_panel_exponent_undetermined(tmp_path):
    """One planar run far from every I* panel: the calibration fits the master curves and
    reports the panel exponent as undetermined, with the (empty) panel counts."""
    from granflow import catalog
    from granflow.calibrate import calibrate
    from granflow.io import write_netcdf
    from granflow.workflow import pool_catalog_planar

    root = one_planar_run_catalog(tmp_path)
    cal = write_netcdf(calibrate(pool_catalog_planar(root)), tmp_path / "calibration.nc")
    catalog.add(cal, kind="calibration", name="calibration_tiny", root=root)
    out = tmp_path / "out"
    assert script("fig04_mu1").main(["--out", str(out), "--catalog", str(root)]) == 0
    assert script("report").main(["--out", str(out), "--catalog", str(root)]) == 0
    text = (out / "REPORT.md").read_text()
    assert "p2 (panel) is not determined: no I* panel holds 3 points yet." in text
    assert "Points in the p2 panels (a panel enters with 3 or more): I* = 0.0003: 0," in text
    row = next(line for line in text.splitlines() if line.startswith("| f1 |"))
    assert row.endswith("|") and "%" in row, row  # largest relative difference from the paper


@pytest.mark.parametrize("boot_se, says", [(0.02, "differs from the paper's 0.154 by"),
                                           (0.05, "p2 is not determined by these data")])
def test_p2_is_reported_as_undetermined_when_its_error_dwarfs_the_papers(boot_se, says):
    """An error more than 3 times the paper's 0.014 (0.05 > 0.042): no comparison is quoted."""
    import xarray as xr

    cal = xr.Dataset({"p2_panel": 0.10, "p2_panel_se": 0.01, "p2_panel_boot_se": boot_se})
    text = "\n".join(script("report").exponent_lines(cal))
    assert says in text
    assert ("combined standard errors" in text) == (boot_se < 0.042)


def test_report_shows_a_current_grid_study_and_flags_a_stale_one(synthetic_catalog):
    """The vortex table takes the grid study's rows while the study's recorded inputs are the
    catalog's, and says the study is of other inputs once an input's sha256 differs."""
    from granflow import catalog

    report = script("report")
    sha = catalog.load_index(synthetic_catalog)["synthetic_inclined_chute_t0.60"].sha256
    row = {"grid": "40x80", "psi_extremum": 0.0123, "psi_abs_max": 0.0123, "y": 5.0, "z": 12.0,
           "transverse_speed_max": 0.03, "wall_time_s": 12.0, "converged": 1}
    study = {"angles": {"0.60": {"rows": [row], "inputs": {"synthetic_inclined_chute_t0.60": sha}}}}
    text = "\n".join(report.vortex_section(synthetic_catalog, study))
    assert "| 0.60 | solver, 40x80 | 0.0123 | (5, 12) | 0.03 | 12 |" in text
    assert "| 0.47 | solver, finer grids | no grid study" in text
    study["angles"]["0.60"]["inputs"]["synthetic_inclined_chute_t0.60"] = "0" * 64
    text = "\n".join(report.vortex_section(synthetic_catalog, study))
    assert "| 0.60 | solver, finer grids | grid study of other inputs" in text
    assert "solver, 40x80" not in text


def test_grid_study_solves_each_current_entry_again_on_finer_grids(tmp_path, monkeypatch):
    """The study solves the case with the entry's settings, the grid alone 2 and 4 times finer,
    takes the entry itself for its own grid, and leaves out an entry of other DEM fields; each
    row is the vortex measure of that solution (a stand-in solver returns SYNTHETIC fields)."""
    import json

    import xarray as xr
    from datasets import solver_chute_entry, solver_dataset

    from granflow import catalog, workflow
    from granflow.io import json_attr, write_netcdf
    from granflow.solver.metrics import vortex_measure
    from granflow.solver.settings import SolverSettings

    root = tmp_path / "catalog"
    root.mkdir()
    dem = catalog.add(write_netcdf(solver_chute_entry(0.60), tmp_path / "dem.nc"),
                      name="synthetic_solver_chute", root=root)
    settings = SolverSettings(gdot_reg=2e-3)
    for angle, sha in ((0.60, dem.sha256), (0.47, "0" * 64)):
        sol = solver_dataset("second_order", angle)
        sol.attrs.update(settings=json_attr(settings.as_dict()), dem_entry=dem.name,
                         dem_sha256=sha)
        catalog.add(write_netcdf(sol, tmp_path / f"sol{angle}.nc"), kind="solver",
                    name=f"solver_second_order_t{angle:.2f}", root=root)

    def fields(ny, nz):
        y, z = (np.arange(ny) + 0.5) * 10.0 / ny, 4.0 + (np.arange(nz) + 0.5) * 16.0 / nz
        Y, Z = np.meshgrid(y, z, indexing="ij")
        v_z = np.cos(np.pi * Y / 10.0) * np.sin(np.pi * (Z - 4.0) / 16.0) * (1 + 10.0 / ny)
        return xr.Dataset({"rho": (("y", "z"), 0.6 + 0.0 * Y), "v_y": (("y", "z"), 0.0 * Y),
                           "v_z": (("y", "z"), 0.01 * v_z)}, coords={"y": y, "z": z},
                          attrs={"wall_time_s": float(ny), "converged": 1})

    calls = []

    def solve_case(angle, s, params, root_):
        calls.append((angle, s, params))
        return fields(s.ny, s.nz)

    monkeypatch.setattr(workflow, "solve_case", solve_case)
    grid_study = script("grid_study")
    got = grid_study.study(root, log=lambda m: None)
    assert list(got["angles"]) == ["0.60"]
    assert [(a, s.ny, s.nz, p) for a, s, p in calls] == [(0.60, 40, 80, "calibration"),
                                                        (0.60, 80, 160, "calibration")]
    assert all(s.gdot_reg == 2e-3 for _, s, _ in calls)
    rows = got["angles"]["0.60"]["rows"]
    assert [r["grid"] for r in rows] == ["20x40", "40x80", "80x160"]
    ref = fields(40, 80)
    want = vortex_measure(ref["rho"].values, ref["v_z"].values, ref["y"].values, ref["z"].values)
    assert rows[1]["psi_extremum"] == pytest.approx(want["psi_extremum"], rel=1e-12)
    assert got["angles"]["0.60"]["inputs"] == {dem.name: dem.sha256}
    json.dumps(got)  # what write() stores


def test_report_sets_runs_in_two_boxes_side_by_side(synthetic_catalog, tmp_path):
    """A SYNTHETIC run copied into another box (Lx 20, Ly 16) beside its original: the box
    section finds the pair and tabulates both boxes' bin means, equal here (the same profile)."""
    import json

    import xarray as xr

    from granflow import catalog

    root = tmp_path / "catalog"
    shutil.copytree(synthetic_catalog, root)
    name, entry = next((n, e) for n, e in sorted(catalog.load_index(root).items())
                       if e.kind == "dem_fields" and e.geometry == "simple_shear")
    ds = xr.load_dataset(root / entry.file)
    params = {**json.loads(ds.attrs["scene_params"]), "Lx": 20.0, "Ly": 16.0, "seed": 7}
    ds.attrs.update(scene_params=json.dumps(params), title=ds.attrs["title"] + " (box copy)")
    ds.to_netcdf(tmp_path / "copy.nc")
    catalog.add(tmp_path / "copy.nc", name=f"{name}_Lx20_Ly16", root=root)
    report = script("report")
    text = "\n".join(report.box_size_section(root, report.data.planar_points(root)))
    assert f"5 d x 5 d ({name}) against 20 d x 16 d ({name}_Lx20_Ly16)" in text
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()
            if line.startswith("| 0.")]
    assert rows
    for cells in rows:
        n_small, n_large = cells[1].split(" / ")
        assert n_small == n_large
        for k in (2, 5, 8):  # mu1, mu2, Theta: the same in both boxes
            assert cells[k] == cells[k + 1] and float(cells[k + 2]) == 0.0


def test_chute_box_lengths_and_stiffness_are_set_side_by_side_with_the_noise_ratio():
    """SYNTHETIC rows: two L_x = 10 d seeds, one 20 d run and one run of 5x stiffer particles
    at tan 0.60; each line quotes its sets' ranges and the P-noise ratio of the means (beside
    sqrt(10/20) for the box); an excluded run and another angle stay out."""
    from types import SimpleNamespace

    keep, drop = SimpleNamespace(excluded=""), SimpleNamespace(excluded="drifts")

    def row(v, noise, se=0.01, window=300.0):
        return {"v_max": v, "v_max_se": 0.05, "layer": 8.0, "decay": 1.5, "decay_se": 0.1,
                "phi_bulk": 0.6, "p_noise": noise, "v_x_se": se, "P_se": 2 * se,
                "window": window}

    by_run = {(0.6, 10.0, 1e4): [("a", keep, row(3.9, 0.4)), ("b", keep, row(4.1, 0.2, 0.03)),
                                 ("c", drop, row(9.0, 9.0))],
              (0.6, 20.0, 1e4): [("d", keep, row(3.0, 0.15, 0.01, 240.0))],
              (0.5, 20.0, 1e4): [("e", keep, row(1.0, 5.0))]}
    lines = script("report").scale_study_lines(by_run)
    text = "\n".join(lines)
    assert "runs in the catalog's view give 3-4.1" in text
    assert "L_x = 10 d (2 runs) against 20 d (1 run): surface v_x 3.9-4.1 against 3 (" in text
    # the mean 4.0 +- 0.05 sqrt(2) / 2 against 3.0 +- 0.05; decay unchanged
    assert f"3 ({-1.0 / np.hypot(0.05 / np.sqrt(2), 0.05):+.2g} combined SE)" in text
    assert "1.5 against 1.5 (+0 combined SE)" in text
    assert f"P noise {0.15 / 0.3:.2g}x the short box's" in text
    assert f"longer box alone: {np.sqrt(0.5):.2g}x" in text
    assert f"dense region {0.01 / 0.02:.2g}x and {0.02 / 0.04:.2g}x" in text
    assert f"window: {np.sqrt(300 * 10 / (240 * 20)):.2g}x)" in text
    assert "Stiffness (k_n/(P d) >= 5e4) is not varied." in text
    stiff = {**by_run, (0.6, 10.0, 5e4): [("f", keep, row(3.5, 0.1, 0.02, 240.0))]}
    text = "\n".join(script("report").scale_study_lines(stiff))
    assert ("Stiffness at tan 0.60, k_n/(P d) = 1e4 (2 runs) against 5e4 (1 run): surface "
            "v_x 3.9-4.1 against 3.5 (") in text
    assert f"P noise {0.1 / 0.3:.2g}x the softer particles'; median" in text
    assert f"window: {np.sqrt(300 / 240):.2g}x)" in text
    assert "20 d (1 run)" in text and "is not varied" not in text
    # the verdict: 4.0 -> 3.5 is -12.5 %, over hypot(0.05 / sqrt(2), 0.05) = 0.061: -8.2 SE
    assert "against the quick box's surface v_x of 4 (the paper about 2.5, -38 %)" in text
    assert (f"k_n/(P d) 5e4: surface v_x -12 % ({-0.5 / np.hypot(0.05 / np.sqrt(2), 0.05):+.2g} "
            "SE: beyond 2 SE), decay length +0 % (+0 SE: within 2 SE)") in text
    assert "L_x 20 d: surface v_x -25 %" in text
    assert "Standard error against box length" not in text  # two box lengths only
    # a 40 d run whose v_x SE falls as (L_x window)^-1/2 from the 20 d run's, P's not at all
    wide = {**stiff, (0.6, 40.0, 1e4): [("g", keep, row(3.0, 0.1, 0.01 / np.sqrt(2), 240.0)
                                             | {"P_se": 0.02})]}
    text = "\n".join(script("report").scale_study_lines(wide))
    x = np.log([10 * 300, 20 * 240, 40 * 240])
    fit = [np.polyfit(x, np.log(se), 1)[0] for se in ([0.02, 0.01, 0.01 / np.sqrt(2)],
                                                      [0.04, 0.02, 0.02])]
    assert (f"(L_x = 10, 20, 40 d): the dense region's median standard error of v_x goes as "
            f"(L_x window)^{fit[0]:.2f}, of P as (L_x window)^{fit[1]:.2f}") in text
    one = "\n".join(script("report").scale_study_lines({k: v for k, v in by_run.items()
                                                        if k[1] == 10.0}))
    assert "One box length and stiffness only" in one


def test_exponent_budget_names_planar_entries_the_measurement_did_not_read(monkeypatch,
                                                                         tmp_path):
    """SYNTHETIC: a campaign measurement that read entry a (sha256 s1) beside a catalog whose
    a changed and that gained b: the REPORT names both and the command, and plans nothing."""
    from types import SimpleNamespace

    report = script("report")
    path = tmp_path / "exponent_scaling.json"
    path.write_text(json.dumps({"inputs": {"a": "s1"}, "exponents": {"p2": {}}}))
    monkeypatch.setattr("granflow.planner.EXPONENT_MEASUREMENTS", path)
    monkeypatch.setattr(report.data.catalog, "planar_entries", lambda root: {
        "a": SimpleNamespace(sha256="s2"), "b": SimpleNamespace(sha256="s3")})
    text = "\n".join(report.exponent_budget_lines(tmp_path))
    assert "other planar entries than the catalog's (a, b)" in text
    assert "python -m benchmarks p2_campaign" in text and "core-hours in all" not in text
