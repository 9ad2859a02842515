"""granflow.io.write_netcdf against xarray's own ``to_netcdf``: the same file content and encodings
(in memory: every variable defined before any is written; dask-backed: chunk by chunk), the CF
flag attributes of booleans, int32 for 64-bit integers that fit, the umask's file mode, and
nothing left behind when a write fails."""

import os
import stat

import numpy as np
import pytest
import xarray as xr

from granflow.io import (
    default_encoding,
    replaced_atomically,
    with_cf_flags,
    write_netcdf,
    write_text,
)


def _dataset(rng):
    z = np.arange(12.0)
    ds = xr.Dataset(
        {"phi": ("z", rng.uniform(0.5, 0.6, 12), {"long_name": "packing fraction", "units": "1"}),
         "phi_se": ("z", rng.uniform(0, 0.01, 12)),
         "valid": ("z", rng.uniform(size=12) > 0.3),
         "kind": ("particle", np.array([0, 1, 2], dtype=np.int8)),
         "traj": (("frame", "particle"), rng.normal(size=(5, 3)).astype(np.float32)),
         "label": ((), "synthetic")},
        coords={"z": z, "frame": np.arange(5), "particle": [1, 2, 3]},
        attrs={"title": "synthetic test data, not DEM output", "n": 3})
    ds["phi"][3] = np.nan
    return ds


def _same_files(a_path, b_path):
    """Identical content, and identical encodings except the file each was read from (compared
    as text, so that NaN fill values compare equal)."""
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        xr.testing.assert_identical(a, b)
        for name in a.variables:
            assert (str({k: v for k, v in a[name].encoding.items() if k != "source"})
                    == str({k: v for k, v in b[name].encoding.items() if k != "source"})), name


@pytest.mark.parametrize("zlib", [False, True])
def test_in_memory_write_equals_xarrays(tmp_path, rng, zlib):
    ds = _dataset(rng)
    encoding = default_encoding(ds, zlib=zlib, chunks={"frame": 2})
    with_cf_flags(ds).to_netcdf(tmp_path / "xarray.nc", encoding=encoding, engine="netcdf4")
    write_netcdf(ds, tmp_path / "granflow.nc", encoding)
    _same_files(tmp_path / "xarray.nc", tmp_path / "granflow.nc")


def test_dask_backed_write_equals_the_in_memory_one(tmp_path, rng):
    ds = _dataset(rng)
    encoding = default_encoding(ds, chunks={"frame": 2})
    write_netcdf(ds, tmp_path / "memory.nc", encoding)
    write_netcdf(ds.chunk({"frame": 2}), tmp_path / "dask.nc", encoding)
    _same_files(tmp_path / "memory.nc", tmp_path / "dask.nc")


def test_failed_write_leaves_nothing(tmp_path, rng):
    ds = _dataset(rng)
    with pytest.raises(ValueError, match="chunksizes"):
        write_netcdf(ds, tmp_path / "bad.nc", {"phi": {"chunksizes": (99, 99)}})
    assert list(tmp_path.iterdir()) == []


def test_64_bit_integers_are_stored_as_int32_where_they_fit(tmp_path):
    import netCDF4

    big = np.array([0, 2**31], dtype=np.int64)  # 2**31 is one beyond int32
    ds = xr.Dataset({"step": ("frame", np.array([-(2**31), 2**31 - 1], dtype=np.int64)),
                     "count": ((), np.int64(7)), "huge": ("frame", big),
                     "kind": ("frame", np.array([0, 2], dtype=np.int8))},
                    coords={"frame": np.arange(2, dtype=np.int64)})
    path = write_netcdf(ds, tmp_path / "ints.nc")
    with netCDF4.Dataset(path) as nc:
        stored = {name: nc[name].dtype for name in ("step", "count", "huge", "kind", "frame")}
    assert stored == {"step": np.int32, "count": np.int32, "huge": np.int64, "kind": np.int8,
                      "frame": np.int32}
    with xr.open_dataset(path) as back:
        for name in ("step", "count", "huge", "kind", "frame"):
            np.testing.assert_array_equal(back[name].values, ds[name].values)


def test_booleans_carry_cf_flags_and_read_back_as_bool(tmp_path, rng):
    import netCDF4

    mask = rng.uniform(size=12) > 0.3
    path = write_netcdf(xr.Dataset({"valid": ("z", mask)}), tmp_path / "mask.nc")
    with netCDF4.Dataset(path) as nc:
        var = nc["valid"]
        assert var.dtype == np.int8
        np.testing.assert_array_equal(var.flag_values, [0, 1])
        assert var.flag_values.dtype == var.dtype and var.flag_meanings == "false true"
    with xr.open_dataset(path) as back:
        assert back["valid"].dtype == bool
        np.testing.assert_array_equal(back["valid"].values, mask)
        # a dataset read back and written again keeps one set of flags
        again = write_netcdf(back.load(), tmp_path / "again.nc")
    with netCDF4.Dataset(again) as nc:
        np.testing.assert_array_equal(nc["valid"].flag_values, [0, 1])


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_outputs_get_the_mode_the_umask_gives(tmp_path, rng, umask):
    """As ``open()`` would create them (0o666 less the umask), not mkstemp's private 0600: the
    netCDF writer and the catalog's index writer."""
    from granflow.catalog.index import INDEX_NAME, save_index

    old = os.umask(umask)
    try:
        nc = write_netcdf(_dataset(rng), tmp_path / "out.nc")
        save_index({}, tmp_path)
        with open(tmp_path / "plain", "w"):
            pass
    finally:
        os.umask(old)
    expected = stat.S_IMODE(os.stat(tmp_path / "plain").st_mode)
    assert expected == 0o666 & ~umask
    for path in (nc, tmp_path / INDEX_NAME):
        assert stat.S_IMODE(os.stat(path).st_mode) == expected, path


def test_replaced_atomically_keeps_the_old_file_when_the_writer_fails(tmp_path):
    """The block writes a temporary file beside the target with the target's suffix; the rename
    happens only when the block ends without error, and a failed block leaves the old file and
    no temporary behind."""
    target = tmp_path / "REPORT.md"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="writer died"):
        with replaced_atomically(target) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".md" and tmp != target
            tmp.write_text("half")
            raise RuntimeError("writer died")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == [
        "REPORT.md"]
    with replaced_atomically(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_write_text_makes_the_folder_and_leaves_only_the_file(tmp_path):
    """write_text creates missing folders and leaves the text, replaced whole, and no temporary."""
    target = tmp_path / "out" / "table.md"
    assert write_text(target, "first") == target and target.read_text() == "first"
    write_text(target, "second\n")
    assert target.read_text() == "second\n" and [p.name for p in target.parent.iterdir()] == [
        "table.md"]
