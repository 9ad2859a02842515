"""The coarse-graining against its stored result: a SYNTHETIC chute trajectory coarse-grained
now against the same one coarse-grained when ``tests/data/synthetic_chute.fields.nc`` was written
(recipe and regeneration command: :mod:`coarse_regression`).

Tolerance: the computation is deterministic, and on one machine the recomputation is bit for bit
the stored one.  ``rtol = 1e-12`` (a few thousand float64 ulps, and ``atol`` the same fraction of
each variable's largest value, for values that cancel to near zero such as the mirrored odd
components on ``y = 0``) leaves room only for rounding that another CPU, numpy or numba may
order differently; any change of a weight, an offset or a formula moves the fields of float32
particle data by far more (a chord weight scaled by 1 + 1e-7 already fails).
"""

import numpy as np
import xarray as xr
from coarse_regression import STORED, synthetic_chute_fields

RTOL = 1e-12


def test_synthetic_chute_fields_equal_the_stored_result(tmp_path):
    got = synthetic_chute_fields(tmp_path)
    with xr.open_dataset(STORED) as stored:
        stored.load()
    assert set(got.variables) == set(stored.variables)
    assert got.attrs["coarse_graining"] == stored.attrs["coarse_graining"]
    for name, ref in stored.variables.items():
        new = got[name].variable
        assert new.dims == ref.dims, name
        assert {k: new.attrs.get(k) for k in ("long_name", "units")} == \
            {k: ref.attrs.get(k) for k in ("long_name", "units")}, name
        if ref.dtype == bool:
            np.testing.assert_array_equal(new.values, ref.values, err_msg=name)
            continue
        scale = np.nanmax(np.abs(ref.values)) if np.isfinite(ref.values).any() else 0.0
        np.testing.assert_allclose(new.values, ref.values, rtol=RTOL, atol=RTOL * scale,
                                   err_msg=name)
