"""granflow.dem.trajectory: the per-particle antisymmetric contact stress from torques, against
the tensor built directly from contact branch vectors and forces (plain numpy), through
``gather_frame`` with a stand-in for the LAMMPS handle; the writer's chunk layout."""

import ctypes

import numpy as np
import pytest
import xarray as xr

from granflow.dem.trajectory import ANTISYMMETRIC_COMPONENTS, gather_frame, write_trajectory

AXIS = {"x": 0, "y": 1, "z": 2}


class FakeLammps:
    """Answers ``gather`` like the LAMMPS Python module: a flat ctypes array in id order."""

    def __init__(self, **per_atom):
        self.per_atom = per_atom

    def gather(self, name, dtype, count):
        values = np.asarray(self.per_atom[name], dtype=float).ravel()
        return (ctypes.c_double * values.size)(*values)


def test_gathered_antisymmetric_stress_equals_that_of_sum_r_f():
    rng = np.random.default_rng(0)
    n, n_contacts = 4, 5
    radius = rng.uniform(0.4, 0.6, n)
    sigma, torque = [], []
    for i in range(n):               # contacts at distance R_i from the centre, random forces
        normal = rng.normal(size=(n_contacts, 3))
        r_c = radius[i] * normal / np.linalg.norm(normal, axis=1, keepdims=True)
        f_c = rng.normal(size=(n_contacts, 3))
        volume = 4.0 / 3.0 * np.pi * radius[i] ** 3
        sigma.append(np.einsum("ca,cb->ab", r_c, f_c) / volume)
        torque.append(np.cross(r_c, f_c).sum(axis=0))     # what LAMMPS accumulates
    lmp = FakeLammps(x=rng.uniform(0, 1, (n, 3)), radius=radius, torque=np.array(torque))
    box = {"xlo": 0.0, "Lx": 1.0, "ylo": 0.0, "Ly": 1.0}
    frame = gather_frame(lmp, ("torque",), box, [])
    assert "stress_xx" not in frame and "vx" not in frame
    for comp in ANTISYMMETRIC_COMPONENTS:
        a, b = AXIS[comp[0]], AXIS[comp[1]]
        expected = [0.5 * (s[a, b] - s[b, a]) for s in sigma]
        np.testing.assert_allclose(frame[f"stress_antisym_{comp}"], expected, rtol=1e-6)


@pytest.mark.parametrize("n_particles, n_frames, frames_per_chunk", [
    (10964, 200, 23), (2644, 600, 99), (2644, 40, 40), (300_000, 3, 1)])
def test_writer_chunks_whole_frames_of_a_fixed_size(tmp_path, n_particles, n_frames,
                                                    frames_per_chunk):
    """2**18 values per stored chunk (23 frames of the quick chute's 10964 particles), never
    more frames than the run has, at least one; float32 and compressed; the data read back
    equal."""
    rng = np.random.default_rng(0)
    z = rng.uniform(0, 30, (n_frames, n_particles)).astype(np.float32)
    ds = xr.Dataset({"z": (("frame", "particle"), z),
                     "radius": ("particle", np.full(n_particles, 0.5, np.float32))},
                    coords={"frame": np.arange(n_frames), "particle": np.arange(n_particles)})
    path = write_trajectory(ds, tmp_path / "traj.nc")
    with xr.open_dataset(path) as back:
        enc = back.z.encoding
        assert enc["chunksizes"] == (frames_per_chunk, n_particles)
        assert enc["zlib"] and back.z.dtype == np.float32
        np.testing.assert_array_equal(back.z.values, z)


def test_blocks_are_written_without_holding_every_frame(tmp_path):
    """A trajectory of 8 blocks: the written file holds each block's frames in order (against
    plain numpy concatenation), and assembling and writing it allocate less than a third of its
    per-particle data (numpy's allocations, traced by tracemalloc), where concatenating the
    blocks in memory took all of it twice."""
    import tracemalloc

    from granflow.dem.trajectory import assemble, save_block

    rng = np.random.default_rng(3)
    n, per_block, names = 40_000, 4, ("x", "y", "z", "vx")
    blocks, expected = [], {k: [] for k in names}
    for b in range(8):
        frames = [{k: rng.random(n, dtype=np.float32) for k in names} for _ in range(per_block)]
        for k in names:
            expected[k] += [f[k] for f in frames]
        path = tmp_path / f"block_{b}.npz"
        save_block(path, frames, steps=list(range(b * per_block, (b + 1) * per_block)),
                   times=[0.5 * s for s in range(b * per_block, (b + 1) * per_block)])
        blocks.append(path)
    static = {"particle": np.arange(1, n + 1), "kind": np.zeros(n, np.int8),
              "radius": np.full(n, 0.5, np.float32)}
    total = sum(np.stack(v).nbytes for v in expected.values())
    # once untraced: the first write imports the netCDF and dask machinery (megabytes of objects)
    write_trajectory(assemble(blocks, static, {"scene": "simple_shear"}), tmp_path / "warm.nc")
    tracemalloc.start()
    write_trajectory(assemble(blocks, static, {"scene": "simple_shear"}), tmp_path / "t.nc")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < total / 3, (peak, total)
    with xr.open_dataset(tmp_path / "t.nc") as ds:
        for k in names:
            assert np.array_equal(ds[k].values, np.stack(expected[k])), k
        assert np.array_equal(ds["step"].values, np.arange(32))
