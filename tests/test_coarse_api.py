"""The labelled layer: hand-placed spheres, dask chunking, the one-pass temperature, laziness,
files and bad input."""

import json
import tracemalloc

import dask.array as da
import numpy as np
import pytest
import xarray as xr
from conftest import force_path
from datasets import (
    STRESS,
    hand_trajectory,
    raising_like,
    synthetic_chute,
    synthetic_trajectory,
    with_antisymmetric_stress,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granflow.coarse import (
    LineGrid,
    PlaneGrid,
    coarse_grain,
    coarse_grain_average,
    coarse_grain_file,
    files,
    open_trajectory,
    parse_grid,
    reference,
    time_average,
)
from granflow.coarse.symmetry import mirror_in_place
from granflow.io import default_encoding, write_netcdf

PLANES = PlaneGrid.spanning(0.0, 10.0, 0.25)


def test_hand_placed_spheres_phi_v_and_temperature():
    # spheres r = 0.5 at z = 2.1 and r = 0.6 at z = 1.8: both cut the plane z = 2
    traj = hand_trajectory([[1, 1, 2.1], [3, 2, 1.8]], [0.5, 0.6], [[1.0, 0, 0], [-2.0, 0.5, 0]])
    f = coarse_grain(traj, PLANES, fields="T").sel(z=2.0).isel(frame=0)
    a = np.pi * np.array([0.25 - 0.01, 0.36 - 0.04])
    assert f.phi.item() == pytest.approx(a.sum() / 30.0, rel=1e-12)
    assert f.d_bar.item() == pytest.approx(a @ [1.0, 1.2] / a.sum(), rel=1e-12)
    vx = (a @ [1.0, -2.0]) / a.sum()
    assert f.v_x.item() == pytest.approx(vx, rel=1e-12)
    assert f.T_xx.item() == pytest.approx(a @ (np.array([1.0, -2.0]) - vx) ** 2 / a.sum(), rel=1e-12)
    # only the r = 0.6 sphere reaches z = 1.25
    g = coarse_grain(traj, PLANES, fields="T").sel(z=1.25).isel(frame=0)
    assert g.v_y.item() == pytest.approx(0.5, rel=1e-12) and g.T_yy.item() == pytest.approx(0, abs=1e-15)
    empty = coarse_grain(traj, PLANES, fields="v").sel(z=5.0).isel(frame=0)
    assert empty.phi.item() == 0 and np.isnan(empty.v_x.item())


def test_stress_fields_of_one_sphere():
    sig = [-1.0, -2.0, -3.0, 0.5, 0.25, -0.125]
    traj = hand_trajectory([[1, 1, 2.0]], [0.5], [[0.3, 0, 0]], stress=[sig])
    f = coarse_grain(traj, PLANES, fields="sigma").sel(z=2.0).isel(frame=0)
    area = np.pi * 0.25
    for c, s in zip(STRESS, sig):
        assert f[f"sigma_c_{c}"].item() == pytest.approx(area * s / 30.0, rel=1e-12)
        assert f[f"sigma_k_{c}"].item() == pytest.approx(0.0, abs=1e-15)  # one particle: T = 0
        assert f[f"sigma_{c}"].item() == pytest.approx(area * s / 30.0, rel=1e-12)


def test_temperature_equals_two_pass_computation(rng):
    traj = synthetic_trajectory(n_particles=500, n_frames=1, seed=7, stress=False)
    f = coarse_grain(traj, PLANES, fields="T").isel(frame=0)
    z = traj.z.values[0].astype(float)
    r = traj.radius.values.astype(float)
    v = np.stack([traj[f"v{a}"].values[0].astype(float) for a in "xyz"])
    p, k, w = reference.plane_triples(z, r, PLANES.z0, PLANES.dz, PLANES.nz)
    wsum = np.bincount(k, w, PLANES.nz)
    with np.errstate(invalid="ignore"):
        mean = np.stack([np.bincount(k, w * v[a][p], PLANES.nz) / wsum for a in range(3)])
        for name, (a, b) in {"xx": (0, 0), "xz": (0, 2), "yy": (1, 1), "yz": (1, 2)}.items():
            dva, dvb = v[a][p] - mean[a][k], v[b][p] - mean[b][k]
            two_pass = np.bincount(k, w * dva * dvb, PLANES.nz) / wsum
            np.testing.assert_allclose(f[f"T_{name}"].values, two_pass, rtol=1e-9, atol=1e-13)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chunks=st.lists(st.integers(1, 4), min_size=1, max_size=7), chute=st.booleans())
def test_dask_equals_numpy_for_any_chunking(chunks, chute):
    traj = (synthetic_chute(n_particles=200, n_frames=7) if chute
            else synthetic_trajectory(n_particles=150, n_frames=7))
    grid = LineGrid(ny=25, nz=25, y0=-3.0) if chute else PLANES
    sizes = []
    for c in chunks:
        if sum(sizes) < 7:
            sizes.append(min(c, 7 - sum(sizes)))
    if sum(sizes) < 7:
        sizes.append(7 - sum(sizes))
    eager = coarse_grain(traj, grid)
    lazy = coarse_grain(traj.chunk(frame=tuple(sizes)), grid)
    assert lazy.phi.chunks is not None
    xr.testing.assert_identical(eager, lazy.compute())


def test_phi_and_v_never_touch_stress():
    traj = synthetic_trajectory(n_particles=100, n_frames=3)
    for c in STRESS:
        traj[f"stress_{c}"] = raising_like(traj[f"stress_{c}"])
    out = coarse_grain(traj, PLANES, fields="phi,v")
    assert "sigma_xx" not in out and np.isfinite(out.phi.values).all()
    with pytest.raises(AssertionError, match="must not be read"):
        coarse_grain(traj, PLANES, fields="sigma").compute()


@pytest.fixture
def trajectory_file(tmp_path):
    path = tmp_path / "traj.nc"
    synthetic_trajectory(n_particles=200, n_frames=12, seed=5).to_netcdf(path)
    return path


def test_open_trajectory_drops_unneeded_variables(trajectory_file):
    with open_trajectory(trajectory_file, fields="phi,v", grid=PLANES) as traj:
        assert not any(n.startswith("stress_") for n in traj.variables)
        assert "x" not in traj and traj.vx.chunks is not None


def test_coarse_grain_file_reads_only_what_the_request_needs(trajectory_file, tmp_path,
                                                              monkeypatch):
    """A request for phi and v reads positions, velocities and the particle metadata from disk,
    never the stress columns nor x."""
    wrapper = xr.backends.netCDF4_.NetCDF4ArrayWrapper
    read, getitem = set(), wrapper.__getitem__

    def recording(self, key):
        read.add(self.variable_name)
        return getitem(self, key)

    monkeypatch.setattr(wrapper, "__getitem__", recording)
    coarse_grain_file(trajectory_file, tmp_path / "fields.nc", grid=PLANES, fields="phi,v",
                      n_blocks=4)
    # the index coordinates are read when the file is opened
    assert read - {"frame", "particle"} == {"z", "vx", "vy", "vz", "radius", "kind", "sim_time"}


def test_coarse_grain_file_output_metadata(trajectory_file, tmp_path):
    out = coarse_grain_file(trajectory_file, tmp_path / "fields.nc", n_blocks=4)
    with xr.open_dataset(out, decode_cf=False) as raw:
        assert "time" not in raw.variables
        for name, var in raw.variables.items():
            assert "long_name" in var.attrs and var.attrs["units"] == "1", name
        for name in ("z",):
            assert "_FillValue" not in raw[name].attrs
        params = json.loads(raw.attrs["coarse_graining"])
        assert params["grid"]["kind"] == "planes" and raw.attrs["scene"] == "simple_shear"
        assert "synthetic" in raw.attrs["history"] and raw.attrs["Conventions"].startswith("CF-")
    with xr.open_dataset(out) as ds:
        for name in ("phi", "v_x", "T_xx", "sigma_xz", "P", "T", "Theta", "L_xz", "gdot", "I",
                     "phi_se", "I_se", "phi_se_resolved", "I_se_resolved", "mask_shear",
                     "mask_wall", "valid"):
            assert name in ds, name
        assert ds.valid.dtype == bool and ds.phi_se_resolved.dtype == bool
        assert ds.phi.dims == ("z",)
        # the wall cut keeps 3 d from each wall surface
        bottom, top = float(ds.wall_surface_bottom), float(ds.wall_surface_top)
        kept = ds.z.values[~ds.mask_wall.values]
        assert kept.min() >= bottom + 3 and kept.max() <= top - 3


def test_coarse_grain_file_takes_the_cut_options(trajectory_file, tmp_path):
    """wall_distance and min_shear reach the file's masks: the wall cut keeps exactly the planes
    at least wall_distance from each wall surface, the shear cut exactly the points whose total
    shear reaches min_shear, as the in-memory time_average with the same options."""
    out = coarse_grain_file(trajectory_file, tmp_path / "f.nc", grid=PLANES, n_blocks=4,
                            wall_distance=4.0, min_shear=3.0)
    with xr.open_dataset(trajectory_file) as traj:
        expected = time_average(coarse_grain(traj.load(), PLANES), n_blocks=4,
                                wall_distance=4.0, min_shear=3.0)
    with xr.open_dataset(out) as ds:
        bottom, top = float(ds.wall_surface_bottom), float(ds.wall_surface_top)
        z = ds.z.values
        np.testing.assert_array_equal(ds.mask_wall.values, (z - bottom < 4.0) | (top - z < 4.0))
        averaging_time = float(traj.sim_time[-1] - traj.sim_time[0])
        np.testing.assert_array_equal(ds.mask_shear.values,
                                      ~(ds.gdot.values * averaging_time >= 3.0))
        assert 0 < ds.mask_shear.values.sum() < ds.mask_shear.size   # the option matters here
        for name in ("mask_wall", "mask_shear", "valid"):
            np.testing.assert_array_equal(ds[name].values, expected[name].values, err_msg=name)
        options = json.loads(ds.attrs["time_averaging"])
        assert (options["wall_distance"], options["min_shear"]) == (4.0, 3.0)


def test_mirror_symmetrises_with_sign_flips(tmp_path):
    traj = synthetic_chute(n_particles=800, n_frames=4)
    path = tmp_path / "chute.nc"
    traj.to_netcdf(path)
    grid = LineGrid(y0=-4.0, ny=33, z0=3.0, nz=33)
    out = coarse_grain_file(path, tmp_path / "f.nc", grid=grid, mirror=True, n_blocks=2)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["mirror_y"] == 1
        flip = ds.isel(y=slice(None, None, -1)).assign_coords(y=ds.y)
        for name, sign in (("v_y", -1), ("T_xy", -1), ("sigma_yz", -1), ("sigma_c_xy", -1),
                           ("v_x", 1), ("T_yy", 1), ("phi", 1), ("sigma_xz", 1)):
            xr.testing.assert_allclose(ds[name], sign * flip[name])


@pytest.mark.parametrize("ny", [1, 2, 7, 8])
def test_mirror_in_place_equals_the_plain_formula(ny):
    """In place, half by half, against ``(f + s flip(f)) / 2`` in one numpy expression: equal
    bit for bit, for odd and even y grids (the centre line of an odd grid is zero where s = -1),
    y on any axis."""
    rng = np.random.default_rng(ny)
    data = rng.normal(size=(3, ny, 5))
    for parity in (1, -1):
        expected = (data + parity * np.flip(data, axis=1)) * 0.5
        np.testing.assert_array_equal(mirror_in_place(data.copy(), parity, axis=1), expected)
    last = rng.normal(size=(2, 3, ny))
    np.testing.assert_array_equal(mirror_in_place(last.copy(), -1, axis=-1),
                                  (last - np.flip(last, axis=-1)) * 0.5)
    with pytest.raises(ValueError, match="parity"):
        mirror_in_place(data, 0.5, axis=1)


@pytest.mark.parametrize("case, match", [
    ("missing", "missing variable.*vx"),
    ("dims", "variable z has dims"),
    ("grid", "no point inside the box"),
    ("nan", "z is not finite at frame 3, particle 18"),
])
def test_bad_input_is_refused_and_nothing_written(tmp_path, case, match):
    traj = synthetic_trajectory(n_particles=50, n_frames=5)
    grid = PLANES
    if case == "missing":
        traj = traj.drop_vars("vx")
    elif case == "dims":
        traj["z"] = traj.z.T
    elif case == "grid":
        grid = PlaneGrid.spanning(50.0, 60.0)
    elif case == "nan":
        traj["z"][3, 17] = np.nan
    path, out = tmp_path / "bad.nc", tmp_path / "out" / "fields.nc"
    traj.to_netcdf(path)
    with pytest.raises(ValueError, match=match):
        coarse_grain_file(path, out, grid=grid, frames_per_chunk=2)
    assert not out.exists()
    assert not out.parent.exists() or not any(out.parent.iterdir())


def test_unknown_field_is_refused():
    with pytest.raises(ValueError, match="unknown field"):
        coarse_grain(synthetic_trajectory(n_frames=1), PLANES, fields="phi,rho")


@settings(max_examples=6, deadline=None)
@given(chunk=st.integers(1, 9), n_blocks=st.integers(1, 6))
def test_time_average_is_independent_of_chunking(chunk, n_blocks):
    traj = synthetic_trajectory(n_particles=150, n_frames=13, seed=2)
    eager = time_average(coarse_grain(traj, PLANES), n_blocks=n_blocks)
    lazy = time_average(coarse_grain(traj.chunk(frame=chunk), PLANES), n_blocks=n_blocks)
    xr.testing.assert_allclose(eager, lazy, rtol=1e-12, atol=1e-15)


def test_grid_specs_and_bounds():
    assert parse_grid("lines") == LineGrid()
    assert parse_grid("planes:z0=1,dz=0.5,zmax=3").z.tolist() == [1.0, 1.5, 2.0, 2.5, 3.0]
    assert LineGrid().y[[0, -1]].tolist() == [-12.0, 12.0] and LineGrid().shape == (97, 97)
    with pytest.raises(ValueError, match="spacing"):
        PlaneGrid(0.0, 0.6, 10)
    with pytest.raises(ValueError, match="kind must be"):
        parse_grid("cubes")


def test_trajectory_without_wall_particles(tmp_path):
    """No kind 1 or 2 (a user's periodic box, say): no wall surfaces, no point cut by the wall
    mask, and the same fields as the in-memory path."""
    traj = synthetic_trajectory(n_particles=200, n_frames=8, seed=6)
    traj["kind"] = xr.zeros_like(traj.kind)
    path = tmp_path / "traj.nc"
    traj.to_netcdf(path)
    with xr.open_dataset(coarse_grain_file(path, tmp_path / "f.nc", grid=PLANES,
                                           n_blocks=2)) as got:
        assert "wall_surface_bottom" not in got and not got.mask_wall.any()
        expected = time_average(coarse_grain(traj, PLANES), n_blocks=2)
        xr.testing.assert_allclose(got.phi, expected.phi, rtol=1e-12)


def test_file_path_equals_in_memory_average(trajectory_file, tmp_path):
    out = coarse_grain_file(trajectory_file, tmp_path / "f.nc", grid=PLANES, n_blocks=3,
                            frames_per_chunk=5)
    with xr.open_dataset(trajectory_file) as traj:
        expected = time_average(coarse_grain(traj.load(), PLANES), n_blocks=3)
    with xr.open_dataset(out) as got:
        for name in ("phi", "v_x", "T_xz", "sigma_xz", "P", "gdot", "phi_se", "I_se", "valid",
                     "wall_surface_bottom", "wall_surface_top"):
            xr.testing.assert_allclose(got[name], expected[name], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n_frames,n_blocks,frames_per_chunk",
                         [(5, 8, None), (11, 4, 3), (23, 3, 10)])
def test_file_path_equals_in_memory_average_on_mirrored_lines(tmp_path, n_frames, n_blocks,
                                                               frames_per_chunk):
    """The fused file path (per-piece sums inside one task per chunk) against time_average of the
    in-memory per-frame fields, on a mirrored line grid with sigma_a: fewer frames than blocks,
    chunks not aligned with blocks plus a partial last block, and chunks that each span block
    edges (10-frame chunks, 7-frame blocks)."""
    grid = LineGrid(y0=-4.0, ny=33, z0=3.0, nz=33)
    fields = "phi,v,T,sigma,sigma_a"
    traj = synthetic_chute(n_particles=500, n_frames=n_frames, seed=9)
    traj = with_antisymmetric_stress(traj, 9)
    path = tmp_path / "chute.nc"
    traj.to_netcdf(path)
    out = coarse_grain_file(path, tmp_path / "f.nc", grid=grid, fields=fields, mirror=True,
                            n_blocks=n_blocks, frames_per_chunk=frames_per_chunk)
    expected = time_average(coarse_grain(traj, grid, fields=fields), n_blocks=n_blocks,
                            mirror=True)
    with xr.open_dataset(out) as got:
        assert set(expected.data_vars) <= set(got.data_vars)
        for name in expected.data_vars:
            xr.testing.assert_allclose(got[name], expected[name], rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("n_frames, frames_per_chunk, frames", [
    (12, 50, None), (23, 5, slice(3, 21)), (23, 4, slice(2, None, 3)), (23, 3, slice(20, 2, -2)),
])
def test_window_chunks_are_those_of_dask_slicing(n_frames, frames_per_chunk, frames):
    sliced = da.zeros(n_frames, chunks=frames_per_chunk)[slice(None) if frames is None else frames]
    assert files.window_chunks(n_frames, frames_per_chunk, frames) == sliced.chunks[0]


@pytest.mark.parametrize("chute", [False, True], ids=["planes", "mirrored-lines"])
def test_eager_file_path_is_bit_identical_to_the_dask_path(tmp_path, monkeypatch, chute):
    """A small trajectory read at once, its chunks' tasks run in this thread, against the same
    file on dask's threads: every variable of the fields file equal to the bit.  5-frame chunks,
    a window that cuts the first and last, 4-frame blocks that split chunks."""
    if chute:
        traj, grid = synthetic_chute(n_particles=400, n_frames=23, seed=3), LineGrid(
            y0=-4.0, ny=33, z0=3.0, nz=17)
    else:
        traj, grid = synthetic_trajectory(n_particles=200, n_frames=23, seed=3), PLANES
    path = tmp_path / "traj.nc"
    traj.to_netcdf(path)
    chunks, average = [], files.coarse_grain_average

    def recording(*args, frame_chunks, **kwargs):
        chunks.append(frame_chunks)
        return average(*args, frame_chunks=frame_chunks, **kwargs)

    monkeypatch.setattr(files, "coarse_grain_average", recording)
    options = dict(grid=grid, frames=slice(3, 21), n_blocks=4, frames_per_chunk=5, mirror=chute)
    eager = coarse_grain_file(path, tmp_path / "eager.nc", **options)
    monkeypatch.setattr(files, "EAGER_BYTES", -1)
    lazy = coarse_grain_file(path, tmp_path / "lazy.nc", **options)
    assert chunks == [(2, 5, 5, 5, 1), None]
    with xr.open_dataset(eager) as a, xr.open_dataset(lazy) as b:
        assert set(a.variables) == set(b.variables) and len(a.data_vars) > 100
        for name in a.variables:
            assert a[name].dtype == b[name].dtype, name
            assert a[name].values.tobytes() == b[name].values.tobytes(), name


@pytest.mark.parametrize("chute", [False, True], ids=["planes", "mirrored-lines"])
def test_plain_numpy_path_is_bit_identical_to_the_compiled_kernels(tmp_path, monkeypatch,
                                                                    chute):
    """A small trajectory's fields file from the plain-numpy sums and errors (no numba) against
    the same file from numba's compiled kernels: every variable equal to the bit, every field
    group, the antisymmetric stress too."""
    from granflow.coarse import plain

    if chute:
        traj, grid = synthetic_chute(n_particles=400, n_frames=23, seed=4), LineGrid(
            y0=-4.0, ny=33, z0=3.0, nz=17)
    else:
        traj, grid = synthetic_trajectory(n_particles=200, n_frames=23, seed=4), PLANES
    traj = with_antisymmetric_stress(traj, 4)
    path = tmp_path / "traj.nc"
    traj.to_netcdf(path)
    calls, fused = [], plain.field_sums
    monkeypatch.setattr(plain, "field_sums", lambda *args: calls.append(1) or fused(*args))
    options = dict(grid=grid, fields="phi,v,T,sigma,sigma_a", n_blocks=4, mirror=chute)
    force_path(monkeypatch, "plain")
    numpy_path = coarse_grain_file(path, tmp_path / "plain.nc", **options)
    assert calls
    force_path(monkeypatch, "compiled")
    compiled = coarse_grain_file(path, tmp_path / "compiled.nc", **options)
    with xr.open_dataset(numpy_path) as a, xr.open_dataset(compiled) as b:
        assert set(a.variables) == set(b.variables) and len(a.data_vars) > 100
        for name in a.variables:
            assert a[name].dtype == b[name].dtype, name
            assert a[name].values.tobytes() == b[name].values.tobytes(), name


def test_the_kernels_path_is_chosen_for_the_whole_trajectory(monkeypatch):
    """A trajectory too large for the plain-numpy path takes the compiled kernels in every chunk,
    however small each chunk is on its own; one small enough takes numpy in every chunk."""
    from granflow import _lazy
    from granflow.coarse import kernels, plain

    traj = synthetic_trajectory(n_particles=200, n_frames=24, seed=5)
    calls, fused = [], plain.field_sums
    monkeypatch.setattr(plain, "field_sums", lambda *args: calls.append(1) or fused(*args))
    monkeypatch.setattr(_lazy, "numba_started", lambda: False)
    total = 24 * 200 * plain.stencil(traj.radius.values, kernels.grid_tuple(PLANES))
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", total - 1)    # a chunk's quarter passes
    compiled = coarse_grain_average(traj, PLANES, n_blocks=4, frame_chunks=(6, 6, 6, 6))
    assert calls == []
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", total)
    numpy_path = coarse_grain_average(traj, PLANES, n_blocks=4, frame_chunks=(6, 6, 6, 6))
    assert len(calls) == 4                   # a task per chunk (blocks of 6 frames)
    xr.testing.assert_identical(numpy_path, compiled)


def test_frame_chunks_must_split_the_frames():
    traj = synthetic_trajectory(n_particles=50, n_frames=6)
    with pytest.raises(ValueError, match=r"frame_chunks \(2, 2\) do not split the 6 frames"):
        coarse_grain_average(traj, PLANES, n_blocks=2, frame_chunks=(2, 2))


def test_file_path_memory_does_not_grow_with_frames(tmp_path):
    """Peak traced memory of coarse_grain_file with two long averaging blocks over many chunks:
    8x the frames (4 -> 32 chunks), at most 50 % more memory, since each chunk's sums are added
    as they come (dask's bookkeeping, a few kB per task, is the growth allowed); one reduction
    over every chunk's task would hold all the chunks' sums.  On dask's synchronous scheduler:
    with threads the peak also counts the chunks that happen to be in flight at once (15 MiB
    against 8 once, on a loaded machine), which is timing, not the graph."""
    import dask

    grid = LineGrid(y0=-4.0, ny=33, z0=3.0, nz=33)
    peaks = []
    for n_frames in (128, 128, 1024):      # the first run compiles and imports
        path = tmp_path / f"chute_{n_frames}.nc"
        traj = synthetic_chute(n_particles=2000, n_frames=n_frames, seed=4)
        write_netcdf(traj, path, default_encoding(traj, chunks={"frame": 32, "particle": 2000}))
        tracemalloc.start()
        with dask.config.set(scheduler="synchronous"):
            coarse_grain_file(path, tmp_path / "f.nc", grid=grid, n_blocks=2,
                              frames_per_chunk=32)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[2] < 1.5 * peaks[1], [p / 2**20 for p in peaks]


# the peak resident memory of this address space (getrusage's maxrss would carry the parent's
# over the exec)
_PEAK_RSS = """
import re, sys
from pathlib import Path
from granflow.coarse.files import coarse_grain_file
from granflow.coarse.grids import LineGrid
coarse_grain_file(sys.argv[1], sys.argv[2], grid=LineGrid(y0=-4.0, ny=9, z0=3.0, nz=9),
                  frames=slice(0, int(sys.argv[3])), n_blocks=2)
print(1024 * int(re.search(r"VmHWM:\\s*(\\d+) kB", Path("/proc/self/status").read_text())[1]))
"""


def test_file_path_resident_memory_does_not_grow_with_frames(tmp_path):
    """The process's peak resident memory (which, unlike traced memory, counts the HDF5 library's
    chunk cache) coarse-graining 22 and 44 frames of one file of one-frame chunks (both through
    dask, above the eager path's size): less than a quarter of the 22 frames' bytes more.
    netCDF-C's default cache (64 MiB per variable) kept every chunk read: the growth was more
    than the frames' bytes."""
    import subprocess
    import sys
    from pathlib import Path

    if not Path("/proc/self/status").exists():
        pytest.skip("needs Linux's /proc/self/status (VmHWM)")
    traj = synthetic_chute(n_particles=60_000, n_frames=44, seed=4)
    path = tmp_path / "chute.nc"
    write_netcdf(traj, path, default_encoding(traj, chunks={"frame": 1, "particle": 60_000}))
    per_frame = sum(traj[n].nbytes for n in traj.data_vars if "frame" in traj[n].dims) / 44
    peaks = [int(subprocess.run([sys.executable, "-c", _PEAK_RSS, str(path),
                                 str(tmp_path / f"f{n}.nc"), str(n)], check=True,
                                capture_output=True, text=True).stdout.split()[-1])
             for n in (22, 44)]
    assert peaks[1] - peaks[0] < 0.25 * 22 * per_frame, (
        [p / 2**20 for p in peaks], 22 * per_frame / 2**20)


def test_mirror_needs_a_y_grid(trajectory_file, tmp_path):
    with pytest.raises(ValueError, match="needs a grid with y"):
        coarse_grain_file(trajectory_file, tmp_path / "f.nc", grid=PLANES, mirror=True)
    assert not (tmp_path / "f.nc").exists()
