"""The ``granflow`` command: parses arguments and calls the library, nothing more."""

from __future__ import annotations

import sys

import click

from granflow.scenes import SCALES, SCENE_NAMES, SceneError, make_scene


def _parse_sets(pairs: tuple[str, ...]) -> dict:
    out = {}
    for pair in pairs:
        if "=" not in pair:
            raise click.BadParameter(f"expected key=value, got {pair!r}", param_hint="--set")
        key, value = pair.split("=", 1)
        out[key.strip()] = value.strip()
    return out


@click.group()
@click.version_option(package_name="granflow")
def main():
    """granflow: DEM scenes, coarse-graining, calibration and the chute solver of Kim & Kamrin (2023)."""


@main.command()
def scenes():
    """List the scenes and their scales (particles, time step, step budget)."""
    click.echo(f"{'scene':<16}{'scale':<7}{'particles':>10}{'k_n':>11}{'dt':>11}{'max steps':>11}"
               f"{'atom-steps':>12}")
    for name in SCENE_NAMES:
        for scale in SCALES:
            s = make_scene(name, scale)
            n, steps = s.n_particles(), s.total_steps_max()
            click.echo(f"{name:<16}{scale:<7}{n:>10}{s.resolved_material.k_n:>11.4g}{s.dt:>11.3g}"
                       f"{steps:>11.3g}{n * steps:>12.3g}")


@main.command()
@click.argument("scene")
@click.option("--scale", type=click.Choice(SCALES), default="quick", show_default=True)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="override a scene parameter")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="trajectory file [default: runs/SCENE_SCALE.traj.nc]")
@click.option("--resume", is_flag=True,
              help="continue a killed run from its last checkpoint (a complete run: exit 0)")
@click.option("--overwrite", is_flag=True,
              help="replace an existing trajectory and clear an unfinished run's checkpoint")
@click.option("--np", "n_ranks", type=int, default=1, show_default=True, help="MPI ranks (mpiexec)")
@click.option("--omp", "omp_threads", type=int, default=1, show_default=True, help="OpenMP threads")
@click.option("--checkpoint-every", type=float, default=300.0, show_default=True,
              help="wall seconds between checkpoints (0: every segment); they never change the "
                   "trajectory")
@click.option("--halt-after-checkpoint", type=int, default=None, hidden=True)
def run(scene, scale, sets, out, resume, overwrite, n_ranks, omp_threads, checkpoint_every,
        halt_after_checkpoint):
    """Run SCENE in LAMMPS and write its particle trajectory (netCDF).

    Exit status: 0 done (or, with --resume, already complete), 2 refused or failed, 130
    interrupted (Ctrl-C; --resume continues).
    """
    from granflow.dem import RunComplete, RunError, RunInterrupted, Runner
    from granflow.dem.mpi import run_scene_mpi
    from granflow.dem.runner import check_run_options

    try:
        sc = make_scene(scene, scale, **_parse_sets(sets))
        out = out or f"runs/{scene}_{scale}.traj.nc"
        check_run_options(n_ranks, omp_threads, checkpoint_every)
        if n_ranks > 1:
            path = run_scene_mpi(sc, out, n_ranks, resume=resume, overwrite=overwrite,
                                 checkpoint_every=checkpoint_every)
        else:
            path = Runner(sc, out, resume=resume, overwrite=overwrite, omp_threads=omp_threads,
                          checkpoint_every=checkpoint_every,
                          halt_after_checkpoint=halt_after_checkpoint).run()
    except RunComplete as exc:
        click.echo(str(exc), err=True)
        path = out
    except RunInterrupted as exc:
        click.echo(f"interrupted: {exc}", err=True)
        sys.exit(130)
    except (SceneError, RunError, PermissionError, IsADirectoryError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(str(path))


@main.command(name="coarse-grain")
@click.argument("trajectory", type=click.Path(exists=True, dir_okay=False))
@click.option("--grid", default=None, metavar="SPEC",
              help="planes:z0=..,dz=..,nz=.. | planes:dz=..,zmax=.. | lines[:...] "
                   "[default: the paper's grid for the scene]")
@click.option("--fields", default="phi,v,T,sigma", show_default=True,
              help="comma-separated subset of phi,v,T,sigma,sigma_a (sigma_a: antisymmetric "
                   "contact stress, from a trajectory with torques)")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="fields file [default: TRAJECTORY with suffix .fields.nc]")
@click.option("--kinds", default=None, help="particle kinds that contribute, e.g. 0 or 0,1,2 [default: all]")
@click.option("--frames", default=None, metavar="START:STOP", help="frame positions of the steady window")
@click.option("--mirror", is_flag=True, help="average the chute with its y -> -y mirror image")
@click.option("--n-blocks", type=int, default=32, show_default=True, help="blocks for the standard errors")
@click.option("--per-frame", is_flag=True, help="write every frame's fields, not the time average")
def coarse_grain(trajectory, grid, fields, out, kinds, frames, mirror, n_blocks, per_frame):
    """Coarse-grain a particle TRAJECTORY into continuum fields (Eqs. 6-10)."""
    from pathlib import Path

    from granflow.coarse import coarse_grain_file
    from granflow.coarse.grids import parse_grid

    out = out or str(Path(trajectory).with_suffix("")).removesuffix(".traj") + ".fields.nc"
    try:
        window = slice(*(int(x) if x else None for x in frames.split(":"))) if frames else None
        path = coarse_grain_file(
            trajectory, out, grid=parse_grid(grid) if grid else None,
            fields=tuple(f for f in fields.split(",") if f),
            kinds=[int(k) for k in kinds.split(",")] if kinds else None,
            frames=window, mirror=mirror, n_blocks=n_blocks, per_frame=per_frame)
    except (ValueError, KeyError, PermissionError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(str(path))


@main.command()
@click.option("--out", type=click.Path(dir_okay=False), default="runs/calibration.nc",
              show_default=True, help="calibration netCDF to write")
@click.option("--table", type=click.Path(dir_okay=False), default=None,
              help="also write the generated comparison with the paper (Markdown)")
@click.option("--scale", default="quick", show_default=True, help="use catalog runs of this scale")
@click.option("--n-boot", type=int, default=200, show_default=True, help="bootstrap replicates over runs")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--register/--no-register", default=True, show_default=True,
              help="add the result to the catalog as calibration_<scale>")
def calibrate(out, table, scale, n_boot, seed, register):
    """Calibrate mu1, mu2, mu3 (Section 2.3) from every planar run in the catalog."""
    import dataclasses
    from pathlib import Path

    from granflow.calibrate import CalibrationSettings, comparison_table
    from granflow.calibrate import calibrate as run_calibration
    from granflow.catalog import CatalogError, add, pooled_planar
    from granflow.io import check_writable, write_netcdf

    try:
        for path in (out, table):
            if path:
                check_writable(path)
        settings = dataclasses.replace(CalibrationSettings(), n_boot=n_boot, seed=seed)
        cal = run_calibration(pooled_planar(scale=scale), settings)
        write_netcdf(cal, out)
        if table:
            Path(table).parent.mkdir(parents=True, exist_ok=True)
            Path(table).write_text(comparison_table(cal))
        if register:
            entry = add(out, kind="calibration", name=f"calibration_{scale}", replace=True)
            click.echo(f"registered {entry.name}: {entry.file}")
    except (CatalogError, ValueError, PermissionError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(out)


@main.command()
@click.option("--angle", type=float, default=None, help="tan(theta) of a catalog chute run")
@click.option("--solver", type=click.Choice(["steady", "projection"]), default="steady", show_default=True)
@click.option("--variant", type=click.Choice(["second_order", "mu2_zero", "mu3_zero", "first_order"]),
              default="second_order", show_default=True)
@click.option("--ny", type=int, default=20, show_default=True)
@click.option("--nz", type=int, default=40, show_default=True)
@click.option("--gdot-reg", type=float, default=1e-3, show_default=True,
              help="shear-rate regularisation gdot = sqrt(2 D':D' + reg^2)")
@click.option("--params", type=click.Choice(["paper", "calibration"]), default="paper",
              show_default=True, help="f1, f2, f3 of the paper or of the catalog's calibration")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="solver netCDF [default: runs/solver_<variant>_t<angle>.nc]")
@click.option("--register", is_flag=True, help="also add the result to the catalog")
@click.option("--missing", is_flag=True,
              help="solve every catalog angle and figure variant the catalog lacks, and register them")
def solve(angle, solver, variant, ny, nz, gdot_reg, params, out, register, missing):
    """Solve the chute cross-section (Section 3.2) with DEM inputs from the catalog."""
    from granflow.catalog import CatalogError
    from granflow.io import check_writable, write_netcdf
    from granflow.solver import SolverDivergence
    from granflow.solver.campaign import entry_name, solve_case, solve_catalog
    from granflow.solver.campaign import register as register_entry

    try:
        if missing:
            solve_catalog(log=click.echo)
            return
        if angle is None:
            raise click.UsageError("give --angle (or --missing)")
        name = entry_name(variant, angle)
        out = check_writable(out or f"runs/{name}.nc")
        ds = solve_case(angle, variant, solver, params, ny=ny, nz=nz, gdot_reg=gdot_reg)
        write_netcdf(ds, out)
        if register:
            click.echo(f"registered {register_entry(ds, name).name}")
    except SolverDivergence as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(3)
    except (CatalogError, ValueError, KeyError, PermissionError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(str(out))


@main.group(name="catalog")
def catalog_group():
    """Inspect, verify and add to the catalog (catalog/index.json)."""


@catalog_group.command(name="list")
def catalog_list():
    """One line per entry: name, kind, geometry, parameters, file."""
    from granflow.catalog import load_index

    for name, e in load_index().items():
        click.echo(f"{name:<28}{e.kind:<12}{e.geometry:<16}{e.params}  {e.file}")


@catalog_group.command(name="verify")
def catalog_verify():
    """Check every entry's checksum and schema; exit 1 on any problem."""
    from granflow.catalog import load_index, verify

    problems = verify()
    for p in problems:
        click.echo(f"problem: {p}", err=True)
    if problems:
        sys.exit(1)
    click.echo(f"catalog ok: {len(load_index())} entries")


@catalog_group.command(name="add")
@click.argument("path", type=click.Path(exists=True, dir_okay=False))
@click.option("--kind", type=click.Choice(["dem_fields", "dem_snapshot", "calibration", "solver"]),
              default="dem_fields", show_default=True)
@click.option("--name", default=None, help="entry name [default: from geometry and parameters]")
@click.option("--replace", is_flag=True, help="replace an entry of the same name")
def catalog_add(path, kind, name, replace):
    """Register PATH in the catalog (atomically: a failed add changes nothing)."""
    from granflow.catalog import CatalogError, add

    try:
        entry = add(path, kind=kind, name=name, replace=replace)
    except CatalogError as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    click.echo(f"added {entry.name}: {entry.file}")


if __name__ == "__main__":
    main()
