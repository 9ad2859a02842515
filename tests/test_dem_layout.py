"""The parallel layout of a run given neither --np nor --omp: MPI ranks on idle cores, bounded by
the particles per rank, and the choice printed."""

import pytest
from click.testing import CliRunner

import granflow.dem
import granflow.dem.mpi
from granflow.cli import main
from granflow.dem.mpi import MIN_PARTICLES_PER_RANK, choose_layout, idle_cores


@pytest.mark.parametrize(("cores", "load", "idle"), [
    (2, 0.0, 2), (2, 0.4, 2), (2, 1.0, 1), (2, 1.6, 1), (2, 9.0, 1), (16, 3.2, 13), (4, 0.0, 4)])
def test_idle_cores_are_the_cores_less_the_load(cores, load, idle):
    assert idle_cores(cores, load) == idle


@pytest.mark.parametrize(("particles", "cores", "load", "ranks"), [
    (10964, 2, 0.1, 2),     # the quick chute on an idle 2-core machine
    (10964, 2, 1.0, 1),     # one core held by another run
    (10964, 16, 0.0, 5),    # bounded by the particles per rank
    (131566, 16, 0.0, 16),  # the paper's chute
    (1440, 2, 0.0, 1),      # a tiny scene
    (2 * MIN_PARTICLES_PER_RANK, 8, 0.0, 2),
])
def test_layout_takes_mpi_ranks_never_threads(particles, cores, load, ranks):
    layout = choose_layout(particles, cores, load)
    assert (layout.mpi_ranks, layout.omp_threads) == (ranks, 1)
    assert f"{ranks} MPI rank(s) x 1 OpenMP thread(s)" in layout.describe()


@pytest.fixture
def calls(monkeypatch, tmp_path):
    """The run command with LAMMPS replaced by recorders, on an idle 2-core machine."""
    seen = {}

    class FakeRunner:
        def __init__(self, scene, out, **kwargs):
            seen["serial"] = kwargs

        def run(self):
            return tmp_path / "out.nc"

    def fake_mpi(scene, out, n_ranks, **kwargs):
        seen["mpi"] = n_ranks
        return tmp_path / "out.nc"

    monkeypatch.setattr(granflow.dem, "Runner", FakeRunner)
    monkeypatch.setattr(granflow.dem.mpi, "run_scene_mpi", fake_mpi)
    monkeypatch.setattr(granflow.dem.mpi.os, "getloadavg", lambda: (0.1, 0.1, 0.1))
    monkeypatch.setattr(granflow.dem.mpi.os, "sched_getaffinity", lambda pid: {0, 1})
    return seen


def test_run_without_np_or_omp_prints_and_takes_the_chosen_layout(calls, tmp_path):
    result = CliRunner().invoke(main, ["run", "inclined_chute", "--out", str(tmp_path / "c.nc")])
    assert result.exit_code == 0, result.output
    assert "layout: 2 MPI rank(s) x 1 OpenMP thread(s)" in result.stderr
    assert calls == {"mpi": 2}


def test_run_with_np_or_omp_keeps_what_was_given(calls, tmp_path):
    result = CliRunner().invoke(main, ["run", "inclined_chute", "--omp", "2",
                                       "--out", str(tmp_path / "c.nc")])
    assert result.exit_code == 0, result.output
    assert "layout:" not in result.stderr
    assert calls["serial"]["omp_threads"] == 2 and "mpi" not in calls
