"""Coarse-graining of a real tiny LAMMPS run against LAMMPS's own global and binned quantities."""

import math

import numpy as np
import pytest
import xarray as xr

from granflow.coarse import PlaneGrid, coarse_grain
from granflow.coarse.files import open_trajectory
from granflow.dem.runner import Runner
from granflow.scenes import make_scene
from granflow.stats import standard_error

pytestmark = pytest.mark.lammps

SLAB = 2.0
COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")


class SlabRunner(Runner):
    """The runner plus LAMMPS's own binning (``compute chunk/atom`` + ``fix ave/chunk``) on the
    frame steps, written to a text file we parse below."""

    slab_file = None

    def _sampling_commands(self):
        fs = self.scene.frame_steps
        return super()._sampling_commands() + [
            f"compute slab_c all chunk/atom bin/1d z 0.0 {SLAB} bound z 0.0 30.0 units box",
            f"fix slab_avg all ave/chunk 1 1 {fs} slab_c density/mass vx norm all ave one "
            f"file {self.slab_file}",
        ]


def read_ave_chunk(path):
    """``{step: array (nchunk, 4) of coord, count, density/mass, vx}`` from a fix ave/chunk file."""
    out, lines = {}, [ln for ln in open(path) if not ln.startswith("#")]
    k = 0
    while k < len(lines):
        step, nchunk, _ = (int(float(v)) for v in lines[k].split())
        block = np.array([[float(v) for v in ln.split()[1:]] for ln in lines[k + 1:k + 1 + nchunk]])
        out[step] = block
        k += 1 + nchunk
    return out


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("slab")
    scene = make_scene("simple_shear", "tiny", Lx=8.0, Ly=8.0, H=16.0, n_frames=40, frame_dt=0.5)
    runner = SlabRunner(scene, tmp / "traj.nc", progress=False)
    runner.slab_file = tmp / "slabs.txt"
    path = runner.run()
    return xr.load_dataset(path), read_ave_chunk(tmp / "slabs.txt"), path


def test_particle_stress_sum_equals_lammps_pressure_virial(run):
    traj, _, _ = run
    volume = 4.0 / 3.0 * math.pi * traj["radius"].values.astype(float) ** 3
    trace = sum(np.abs(traj[f"virial_{c}"].values) for c in ("xx", "yy", "zz"))
    for c in COMPONENTS:
        ours = traj[f"stress_{c}"].values.astype(float) @ volume
        rel = np.abs(ours - traj[f"virial_{c}"].values) / trace
        assert rel.max() < 1e-6, (c, rel.max())


def test_grid_integral_of_contact_stress_converges_to_the_particle_sum(run):
    traj, _, path = run
    one = open_trajectory(path, fields="sigma").isel(frame=slice(0, 2)).load()
    volume = 4.0 / 3.0 * math.pi * one["radius"].values.astype(float) ** 3
    exact = np.array([one[f"stress_{c}"].values.astype(float) @ volume for c in COMPONENTS])
    area = float(traj.attrs["Lx"]) * float(traj.attrs["Ly"])
    zmax = float(traj["z"].max()) + 1.0
    errors = []
    for dz in (0.25, 0.1, 0.05):
        f = coarse_grain(one, PlaneGrid.spanning(-1.0, zmax, dz), fields="sigma")
        grid_sum = np.array([f[f"sigma_c_{c}"].sum("z").values * dz * area for c in COMPONENTS])
        errors.append(np.abs(grid_sum - exact).max() / np.abs(exact[:3]).max())
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[-1] < 1e-3


def slab_volume_cut_minus_by_centre(traj, lo, hi):
    """Per frame: the particles' volume inside ``lo < z < hi`` (spheres cut by the two planes)
    less the volume of the particles whose centre lies there (LAMMPS's binning), over the slab's
    volume; plain numpy, from ``pi (r^2 u - u^3 / 3)``, the volume of a sphere below ``u``
    from its centre, less its value at ``-r``."""
    z = traj["z"].values.astype(float)
    r = traj["radius"].values.astype(float)[None, :]

    def below(u):  # volume of each sphere below height u relative to its centre
        u = np.clip(u, -r, r)
        return math.pi * (r**2 * (u + r) - (u**3 + r**3) / 3.0)

    cut = below(hi - z) - below(lo - z)
    whole = 4.0 / 3.0 * math.pi * r**3 * ((z > lo) & (z < hi))
    volume = float(traj.attrs["Lx"]) * float(traj.attrs["Ly"]) * (hi - lo)
    return (cut - whole).sum(axis=1) / volume


def test_density_and_velocity_profiles_agree_with_lammps_binning(run):
    """phi and v_x of the bulk (LAMMPS's 2 d slabs at least 2 d from either wall) agree with
    fix ave/chunk within 3 standard errors of their frame-by-frame difference; the frames are
    correlated, so the error comes from the autocorrelation time of the difference series
    (granflow.stats; the tiny run's frames do not resolve it, so that the error is if anything too
    small and the check stricter).  The box is larger than the tiny preset (16 d gap): in the 8 d gap
    the wall layering reaches the middle, where the two weightings (volume cut by a plane, whole
    particles by their centre) then differ by about 2 %.  The difference at the bounds lo and hi
    is computed from the particles and added to LAMMPS's phi (see
    :func:`slab_volume_cut_minus_by_centre`)."""
    traj, slabs, path = run
    lmp = np.stack([slabs[int(s)] for s in traj["step"].values])  # (frame, chunk, 4)
    dz = 0.05
    grid = PlaneGrid.spanning(dz / 2, 30.0 - dz / 2, dz)
    f = coarse_grain(open_trajectory(path, fields=("phi", "v")), grid, fields=("phi", "v")).compute()
    bottom = float(traj["z"].values[:, traj["kind"].values == 1].max())
    top = float(traj["z"].values[:, traj["kind"].values == 2].min())
    lo = SLAB * math.ceil((bottom + 2.0) / SLAB)
    hi = SLAB * math.floor((top - 2.0) / SLAB)
    assert hi > lo
    chunks = slice(int(round(lo / SLAB)), int(round(hi / SLAB)))
    count = lmp[:, chunks, 1]
    phi_lmp = lmp[:, chunks, 2].mean(axis=1)  # mass density, rho_s = 1; slabs of equal volume
    vx_lmp = (lmp[:, chunks, 3] * count).sum(axis=1) / count.sum(axis=1)
    inside = (f["z"].values > lo) & (f["z"].values < hi)
    w = f["phi"].values[:, inside]
    phi_ours = w.mean(axis=1)
    vx_ours = (f["v_x"].values[:, inside] * w).sum(axis=1) / w.sum(axis=1)
    # the two weightings of phi differ by the volume of the particles that straddle lo and hi,
    # a real difference (0.3 % of phi in a run with layering near the bounds): taken out exactly
    phi_lmp = phi_lmp + slab_volume_cut_minus_by_centre(traj, lo, hi)
    for ours, theirs in ((phi_ours, phi_lmp), (vx_ours, vx_lmp)):
        diff = ours - theirs
        se = float(standard_error(diff)[0])
        assert abs(diff.mean()) < 3 * se, (diff.mean(), se)
        assert se < 0.05 * abs(theirs.mean())  # the comparison has teeth
