"""LAMMPS's timing breakdown: parsed from a stored log, summed over chunks, recorded by a run."""

import json
from pathlib import Path

import pytest
import xarray as xr

from granflow.catalog.store import describe_run
from granflow.dem import run_scene
from granflow.dem.timing import LogTail, add_runs, parse_runs, summary
from granflow.scenes import make_scene

#: A log of LAMMPS 22 Jul 2025 (the project's wheel) on 2 MPI ranks: ``run 500``, then
#: ``run 300 pre no post no`` (no breakdown), then ``run 400 pre no``.
LOG = Path(__file__).parent / "data" / "lammps_timing_2ranks.log"
#: The ``%total`` column LAMMPS printed for the first run.
PERCENT_FIRST = {"Pair": 1.52, "Neigh": 2.23, "Comm": 41.16, "Output": 0.01, "Modify": 2.95,
                 "Other": 52.12}


def test_each_run_gets_its_loop_time_and_average_section_times():
    runs = parse_runs(LOG.read_text())
    assert [(r.loop_s, r.steps, r.atoms, r.procs) for r in runs] == [
        (0.457805, 500, 1240, 2), (0.266488, 300, 1240, 2), (0.308089, 400, 1240, 2)]
    # the avg column, not min or max
    assert runs[0].sections == {"Pair": 0.0069534, "Neigh": 0.010231, "Comm": 0.18842,
                                "Output": 4.8501e-05, "Modify": 0.013526, "Other": 0.2386}
    assert runs[1].sections == {}  # post no: no table
    assert [r.cpu_percent for r in runs] == [32.6, None, 31.5]
    # 1.354 Matom-step/s in LAMMPS's performance line, over 2 ranks at 32.6 % CPU each
    assert runs[0].atom_steps_per_cpu_s == pytest.approx(1.354e6 / (2 * 0.326), rel=1e-3)
    assert runs[2].sections["Comm"] == 0.12272 and runs[2].sections["Other"] == 0.1685


def test_shares_of_one_run_are_lammps_own_percentages():
    first = parse_runs(LOG.read_text())[:1]
    shares = summary(add_runs({}, first))["percent"]
    assert shares.keys() == PERCENT_FIRST.keys()
    for name, percent in PERCENT_FIRST.items():
        assert shares[name] == pytest.approx(percent, abs=0.006), name


def test_totals_over_chunks_do_not_depend_on_how_the_log_was_read():
    runs = parse_runs(LOG.read_text())
    at_once = add_runs({}, runs)
    in_steps = add_runs(json.loads(json.dumps(add_runs({}, runs[:1]))), runs[1:])
    assert in_steps == at_once
    assert at_once["loop_s"] == pytest.approx(0.457805 + 0.266488 + 0.308089, rel=1e-12)
    assert at_once["steps"] == 1200 and at_once["runs"] == 3
    assert at_once["runs_without_table"] == 1
    assert at_once["cpu_s"] == pytest.approx(2 * (0.457805 * 0.326 + 0.308089 * 0.315))
    assert at_once["sections_s"]["Pair"] == pytest.approx(0.0069534 + 0.0056569, rel=1e-12)


def test_a_row_without_an_average_time_is_refused_by_name():
    text = LOG.read_text().replace("| 0.010231   |", "| n/a   |", 1)
    with pytest.raises(ValueError, match="Neigh"):
        parse_runs(text)


def test_log_tail_reads_only_what_was_appended_after_it_was_made(tmp_path):
    path = tmp_path / "log.lammps"
    path.write_text("an earlier session\n")
    tail = LogTail(path)
    assert tail.read() == ""
    with open(path, "a") as fh:
        fh.write("Loop time of 1.5 on 1 procs for 10 steps with 5 atoms\n")
    assert parse_runs(tail.read())[0].loop_s == 1.5
    assert tail.read() == ""
    assert LogTail(tmp_path / "missing.log").read() == ""


@pytest.mark.lammps
def test_a_run_records_a_breakdown_that_adds_up_to_its_measured_loop_time(tmp_path):
    scene = make_scene("simple_shear", "tiny", t_steady_max=1.0, require_steady=False,
                       n_frames=2)
    ds = xr.load_dataset(run_scene(scene, tmp_path / "ss.nc", progress=False))
    timing = json.loads(ds.attrs["lammps_timing"])
    assert timing["runs_without_table"] == 0
    assert timing["steps"] == ds.attrs["steps"]
    assert set(timing["seconds"]) == {"Pair", "Neigh", "Comm", "Output", "Modify", "Other"}
    assert sum(timing["percent"].values()) == pytest.approx(100.0, abs=0.01)
    # LAMMPS's loop time against the runner's own clock around each run command, which also
    # holds each command's setup (a neighbour build and a force evaluation) and end-of-run
    # statistics: a cost per command, not per step, so the gap is bounded per command (measured
    # 0.9 ms idle, 3.5 ms with a DEM run beside; 10 ms leaves room for a loaded machine)
    measured = ds.attrs["lammps_run_time_s"]
    assert timing["runs"] > 100
    assert measured - 0.010 * timing["runs"] <= timing["loop_s"] <= measured
    assert timing["atom_steps_per_s"] == pytest.approx(
        ds.attrs["atom_steps_per_s"] * measured / timing["loop_s"], rel=1e-9)
    assert timing["atom_steps_per_cpu_s"] >= 0.99 * timing["atom_steps_per_s"]
    # and the catalog entry of the run's fields carries it
    assert describe_run(ds)["summary"]["lammps_timing"] == {k: timing[k]
                                                            for k in ("loop_s", "percent")}
    assert "lammps_timing" not in describe_run(xr.Dataset())["summary"]
