"""The ``granflow`` command: parses arguments and calls the library, nothing more."""

from __future__ import annotations

import sys

import click
from click.core import ParameterSource

from granflow.catalog.kinds import KINDS
from granflow.scenes import SCALES, SCENE_NAMES, make_scene
from granflow.solver.settings import DEFAULTS, TOPS
from granflow.solver.variants import GRANULAR_VARIANTS

#: The netCDF library's error code for a file of unknown format (NC_ENOTNC), as OSError.errno.
NC_NOT_NETCDF = -51


def _parse_sets(pairs: tuple[str, ...]) -> dict:
    out = {}
    for pair in pairs:
        if "=" not in pair:
            raise click.BadParameter(f"expected key=value, got {pair!r}", param_hint="--set")
        key, value = pair.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def _integers(text: str, sep: str, option: str, allow_empty: bool = False) -> list:
    """The whole numbers of ``text`` split at ``sep`` (an empty part is None where allowed)."""
    values = []
    for part in text.split(sep):
        if allow_empty and not part.strip():
            values.append(None)
            continue
        try:
            values.append(int(part))
        except ValueError:
            raise click.BadParameter(f"{part!r} is not a whole number", param_hint=option) from None
    return values


def _frame_window(text: str) -> slice:
    """``START:STOP`` (either may be empty) as a slice of frame positions."""
    bounds = _integers(text, ":", "--frames", allow_empty=True)
    if len(bounds) != 2:
        raise click.BadParameter(f"expected START:STOP, got {text!r}", param_hint="--frames")
    return slice(*bounds)


def _error_message(exc: BaseException) -> str:
    """One line for a failure the user can act on; an unreadable file is named as such."""
    if isinstance(exc, OSError) and exc.filename is not None:
        if exc.errno == NC_NOT_NETCDF:
            return f"{exc.filename}: not a netCDF file"
        if exc.errno is not None and exc.errno < 0:  # the other netCDF library error codes
            return f"{exc.filename}: unreadable netCDF file, truncated or damaged ({exc.strerror})"
        return f"{exc.filename}: {exc.strerror or exc}"
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    return str(exc)


def _is_user_error(exc: BaseException) -> bool:
    """Bad input (ValueError, KeyError for a missing name), a file that cannot be read or written
    (OSError) or one of granflow's own errors; anything else is a bug and keeps its traceback."""
    return (isinstance(exc, (ValueError, KeyError, OSError))
            or type(exc).__module__.split(".")[0] == "granflow")


class GranflowGroup(click.Group):
    """The ``granflow`` group: a command that fails on bad input, an unreadable or unwritable file
    or a solver that does not converge ends with one line ``error: ...`` on stderr and exit
    status 2 (or the error's own ``exit_status``, 3 for :class:`granflow.SolverDivergence`)."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except Exception as exc:
            if not _is_user_error(exc):
                raise
            click.echo(f"error: {_error_message(exc)}", err=True)
            ctx.exit(getattr(exc, "exit_status", 2))


@click.group(cls=GranflowGroup)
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
@click.option("--np", "n_ranks", type=int, default=None,
              help="MPI ranks (mpiexec) [default: chosen from idle cores and particles]")
@click.option("--omp", "omp_threads", type=int, default=None, help="OpenMP threads [default: 1]")
@click.option("--checkpoint-every", type=float, default=300.0, show_default=True,
              help="wall seconds between checkpoints (0: every segment); they never change the "
                   "trajectory")
@click.option("--halt-after-checkpoint", type=int, default=None, hidden=True)
def run(scene, scale, sets, out, resume, overwrite, n_ranks, omp_threads, checkpoint_every,
        halt_after_checkpoint):
    """Run SCENE in LAMMPS and write its particle trajectory (netCDF).

    Exit status: 0 done (or, with --resume, already complete), 2 refused or failed, 4 the
    flow jammed (nothing sampled; with --np >= 2 this reads 2), 130 interrupted (Ctrl-C;
    --resume continues).
    """
    from granflow.dem import RunComplete, Runner
    from granflow.dem.mpi import choose_layout, run_scene_mpi
    from granflow.dem.runner import check_run_options

    sc = make_scene(scene, scale, **_parse_sets(sets))
    out = out or f"runs/{scene}_{scale}.traj.nc"
    check_run_options(1 if n_ranks is None else n_ranks,
                      1 if omp_threads is None else omp_threads, checkpoint_every)
    if n_ranks is None and omp_threads is None:
        layout = choose_layout(sc.n_particles())
        click.echo(layout.describe(), err=True)
        n_ranks, omp_threads = layout.mpi_ranks, layout.omp_threads
    n_ranks, omp_threads = n_ranks or 1, omp_threads or 1
    try:
        if n_ranks > 1:
            path = run_scene_mpi(sc, out, n_ranks, resume=resume, overwrite=overwrite,
                                 checkpoint_every=checkpoint_every,
                                 halt_after_checkpoint=halt_after_checkpoint)
        else:
            path = Runner(sc, out, resume=resume, overwrite=overwrite, omp_threads=omp_threads,
                          checkpoint_every=checkpoint_every,
                          halt_after_checkpoint=halt_after_checkpoint).run()
    except RunComplete as exc:  # --resume of a finished run: nothing to do, not an error
        click.echo(str(exc), err=True)
        path = out
    click.echo(str(path))


@main.command(name="plan")
@click.argument("scene", required=False)
@click.option("--scale", type=click.Choice(SCALES), default="quick", show_default=True)
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="override a scene parameter")
@click.option("--target", required=True, metavar="QUANTITY_se<VALUE@I=VALUE | p2_se<VALUE",
              help="standard error to reach at an inertial number, e.g. mu_se<0.005@I=1e-3 "
                   "(QUANTITY: v_x, P, mu, Theta); or of a Theta exponent after a campaign of "
                   "the catalog's planar mix, e.g. p2_se<0.04 (p1, p2; no SCENE)")
@click.option("--cores", type=int, default=1, show_default=True, help="cores for the wall time")
@click.option("--measurements", type=click.Path(dir_okay=False), default=None,
              help="measured error scalings [default: granflow/data/error_scaling.json, for an "
                   "exponent granflow/data/exponent_scaling.json]")
def plan(scene, scale, sets, target, cores, measurements):
    """Estimate the averaging time, steps, particles and core-hours a run of SCENE needs to reach
    --target, or the core-hours a campaign needs for an exponent's, from the measured error
    scalings and throughput, and say what each rests on."""
    from granflow import planner

    goal = planner.parse_target(target)
    if goal.exponent:
        given = [f"SCENE {scene!r}"] if scene is not None else []
        given += [f"--set {s}" for s in sets]
        if click.get_current_context().get_parameter_source("scale").name != "DEFAULT":
            given.append(f"--scale {scale}")
        if given:
            raise click.UsageError(f"--target {target!r} plans a campaign of the catalog's "
                                   f"planar mix, not a run of one scene: give no SCENE, --set "
                                   f"or --scale (got {', '.join(given)})")
        estimate = planner.plan_exponent(
            goal, planner.load_exponent_measurements(measurements), cores)
    else:
        if scene is None:
            raise click.UsageError(f"--target {target!r} needs the SCENE to plan a run of")
        sc = make_scene(scene, scale, **_parse_sets(sets))
        estimate = planner.plan(sc, goal, planner.load_measurements(measurements), cores)
    for line in estimate.lines():
        click.echo(line)


@main.command(name="coarse-grain")
@click.argument("trajectories", nargs=-1, required=True,
                type=click.Path(exists=True, dir_okay=False))
@click.option("--grid", default=None, metavar="SPEC",
              help="planes:z0=..,dz=..,nz=.. | planes:z0=..,dz=..,zmax=.. | lines[:y0=..,dy=..,"
                   "ny=..,z0=..,dz=..,nz=..] [default: the paper's grid for the scene]")
@click.option("--fields", default="phi,v,T,sigma", show_default=True,
              help="comma-separated subset of phi,v,T,sigma,sigma_a (sigma_a: antisymmetric "
                   "contact stress, from a trajectory with torques)")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="fields file, not the trajectory itself; one TRAJECTORY only [default: "
                   "each TRAJECTORY with suffix .fields.nc]")
@click.option("--kinds", default=None, help="particle kinds that contribute, e.g. 0 or 0,1,2 [default: all]")
@click.option("--frames", default=None, metavar="START:STOP", help="frame positions of the steady window")
@click.option("--mirror", is_flag=True, help="average the chute with its y -> -y mirror image")
@click.option("--n-blocks", type=int, default=32, show_default=True, help="blocks for the standard errors")
@click.option("--per-frame", is_flag=True, help="write every frame's fields, not the time average")
@click.option("--scheduler", default=None, metavar="SPEC",
              help="threads | local[:N] (a dask.distributed LocalCluster of N processes) | "
                   "ADDRESS of a dask.distributed scheduler [default: dask's configuration]")
def coarse_grain(trajectories, grid, fields, out, kinds, frames, mirror, n_blocks, per_frame,
                 scheduler):
    """Coarse-grain particle TRAJECTORIES into continuum fields (Eqs. 6-10), one fields file
    each, in one process (the start-up is paid once); prints each file as it is written.  On
    a failure the files already written stay (each is complete) and the command stops."""
    from pathlib import Path

    from granflow.coarse import coarse_grain_file
    from granflow.coarse.grids import parse_grid
    from granflow.coarse.scheduler import open_scheduler

    if out and len(trajectories) > 1:
        raise click.UsageError("--out names one fields file: give one TRAJECTORY with it")
    outs = [out or str(Path(t).with_suffix("")).removesuffix(".traj") + ".fields.nc"
            for t in trajectories]
    clash = [o for o in set(outs) if outs.count(o) > 1]
    if clash:
        raise click.UsageError(f"two trajectories would write one fields file: {clash[0]}")
    options = dict(grid=parse_grid(grid) if grid else None,
                   fields=tuple(f for f in fields.split(",") if f),
                   kinds=_integers(kinds, ",", "--kinds") if kinds else None,
                   frames=_frame_window(frames) if frames else None, mirror=mirror,
                   n_blocks=n_blocks, per_frame=per_frame)
    with open_scheduler(scheduler) as where:
        for i, (trajectory, target) in enumerate(zip(trajectories, outs)):
            try:
                path = coarse_grain_file(trajectory, target, scheduler=where, **options)
            except Exception:
                if len(trajectories) > 1:
                    click.echo(f"stopped at {trajectory} ({i} of {len(trajectories)} written)",
                               err=True)
                raise
            click.echo(str(path))


@main.command()
@click.option("--out", type=click.Path(dir_okay=False), default="runs/calibration.nc",
              show_default=True, help="calibration netCDF to write")
@click.option("--table", type=click.Path(dir_okay=False), default=None,
              help="also write the generated comparison with the paper (Markdown)")
@click.option("--scale", default="quick", show_default=True, help="use catalog runs of this scale")
@click.option("--n-boot", type=int, default=200, show_default=True, help="bootstrap replicates over runs")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--register", is_flag=True,
              help="also add the result to the catalog as calibration_<scale>, replacing it")
def calibrate(out, table, scale, n_boot, seed, register):
    """Calibrate mu1, mu2, mu3 (Section 2.3) from every planar run in the catalog.

    Writes --out only; the catalog changes only with --register."""
    from granflow.calibrate import CalibrationSettings
    from granflow.workflow import calibrate_catalog, calibration_name

    settings = CalibrationSettings(n_boot=n_boot, seed=seed)
    entry = calibrate_catalog(out, table, scale, settings, register)
    if entry is not None:
        click.echo(f"registered {entry.name}: {entry.file}")
    else:
        click.echo(f"not registered (--register adds it as {calibration_name(scale)})", err=True)
    click.echo(out)


@main.command()
@click.option("--angle", type=float, default=None, help="tan(theta) of a catalog chute run")
@click.option("--solver", type=click.Choice(["steady", "projection"]), default=DEFAULTS.solver,
              show_default=True)
@click.option("--variant", type=click.Choice(tuple(GRANULAR_VARIANTS)), default=DEFAULTS.variant,
              show_default=True)
@click.option("--ny", type=int, default=DEFAULTS.ny, show_default=True)
@click.option("--nz", type=int, default=DEFAULTS.nz, show_default=True)
@click.option("--top", type=click.Choice(TOPS), default=DEFAULTS.top, show_default=True,
              help="flat top under the DEM traction, or a traction-free free surface h(y) "
                   "solved for (steady solver; entry solver[_paper]_free_surface_VARIANT_tANGLE)")
@click.option("--gdot-reg", type=float, default=DEFAULTS.gdot_reg, show_default=True,
              help="shear-rate regularisation gdot = sqrt(2 D':D' + reg^2)")
@click.option("--params", type=click.Choice(["calibration", "paper"]), default="calibration",
              show_default=True, help="f1, f2, f3 of the catalog's calibration or of the paper")
@click.option("--max-wall-time", type=click.FloatRange(min=0, min_open=True), default=3600.0,
              show_default=True, metavar="SECONDS",
              help="wall-time limit of --solver projection; not steady by then: exit 3")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="solver netCDF [default: runs/<its catalog entry name>.nc]")
@click.option("--theta", type=click.Choice(["dem", "closure", "closure_wall"]), default="dem",
              show_default=True,
              help="Theta and phi from DEM, or predicted by the energy closure fitted on the "
                   "planar runs (issue #18; entry solver_theta_closure_VARIANT_tANGLE; with "
                   "--top free_surface the fully predictive chute, issue #19, entry "
                   "solver_theta_closure_free_surface_VARIANT_tANGLE), or with the planar walls' "
                   "law at the base (closure_wall, flat top; solver_theta_wall_VARIANT_tANGLE)")
@click.option("--register", is_flag=True, help="also add the result to the catalog")
@click.option("--missing", is_flag=True,
              help="solve every catalog angle, figure variant, parameter source and top the "
                   "catalog lacks or holds stale, and register them")
@click.pass_context
def solve(ctx, angle, solver, variant, ny, nz, top, gdot_reg, params, max_wall_time, out,
          theta, register, missing):
    """Solve the chute cross-section (Section 3.2) with DEM inputs from the catalog."""
    from granflow.solver.settings import SolverSettings
    from granflow.workflow import solve_catalog, solve_to_file

    if missing:
        solve_catalog(log=click.echo, thetas=("dem", "closure", "closure_wall"))
        return
    if angle is None:
        raise click.UsageError("give --angle (or --missing)")
    options = {"max_wall_time": max_wall_time} if solver == "projection" else {}
    if not options and ctx.get_parameter_source("max_wall_time") != ParameterSource.DEFAULT:
        raise click.BadParameter("applies to --solver projection only", param_hint="--max-wall-time")
    if top == "free_surface" and solver != "steady":
        raise click.BadParameter("a free surface needs --solver steady", param_hint="--top")
    settings = SolverSettings(solver=solver, variant=variant, ny=ny, nz=nz, gdot_reg=gdot_reg,
                              solver_options=options, top=top)
    path, entry = solve_to_file(angle, settings, params, out, register, theta=theta)
    if entry is not None:
        click.echo(f"registered {entry.name}")
    click.echo(str(path))


@main.group(name="catalog")
def catalog_group():
    """Inspect, verify and add to the catalog (catalog/index.json)."""


@catalog_group.command(name="list")
def catalog_list():
    """One line per entry: name, kind, geometry, parameters, file."""
    from granflow.catalog import load_index

    for name, e in load_index().items():
        note = f"  EXCLUDED: {e.excluded}" if e.excluded else ""
        click.echo(f"{name:<28}{e.kind:<12}{e.geometry:<16}{e.params}  {e.file}{note}")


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
@click.option("--kind", type=click.Choice(KINDS), default="dem_fields", show_default=True)
@click.option("--name", default=None, help="entry name [default: from geometry and parameters]")
@click.option("--replace", is_flag=True, help="replace an entry of the same name")
def catalog_add(path, kind, name, replace):
    """Register PATH in the catalog (atomically: a failed add changes nothing)."""
    from granflow.catalog import add

    entry = add(path, kind=kind, name=name, replace=replace)
    click.echo(f"added {entry.name}: {entry.file}")


@catalog_group.command(name="exclude")
@click.argument("names", nargs=-1, required=True)
@click.option("--reason", required=True, help="why, as REPORT.md and `catalog list` will show it")
def catalog_exclude(names, reason):
    """Leave entries NAMES out of every view (calibration, solver, figures); files stay."""
    from granflow.catalog import exclude

    if not reason.strip():
        raise click.BadParameter("give the reason for the exclusion", param_hint="--reason")
    for e in exclude(names, reason):
        click.echo(f"excluded {e.name}: {e.excluded}")


@catalog_group.command(name="include")
@click.argument("names", nargs=-1, required=True)
def catalog_include(names):
    """Bring excluded entries NAMES back into the views."""
    from granflow.catalog import exclude

    for e in exclude(names, ""):
        click.echo(f"included {e.name}")


if __name__ == "__main__":
    main()
