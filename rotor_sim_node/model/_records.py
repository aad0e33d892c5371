"""Named records for the numba kernels' parameters and scalar state (instead of magic-index arrays).

A record is one element of a numpy structured array with the ``np.record`` type, so both Python and
the kernels read and write it by field name (``rub.clearance``, ``ub.omega``); a kernel gets the
1-element array (:func:`record_array`) and reads its element ``a[0]`` by reference, so its writes reach
the record. Groups of arrays and records travel as namedtuples (``newmark.LocalForces.kernel_args``, the integrators' records in
``_kernels``, ``_dense_kernels``, ``_reduced_kernels``, ``_varspeed_kernels``): one argument per
group, so a new field touches the record and the code that reads it, not every kernel signature.
"""
from __future__ import annotations

import numpy as np

__all__ = ["record_dtype", "new_record", "record_array"]


def record_dtype(**fields) -> np.dtype:
    """A record dtype from ``name=format`` pairs (in that order; aligned, of numpy's record type)."""
    return np.dtype((np.record, np.dtype(list(fields.items()), align=True)))


def new_record(dtype: np.dtype, **values) -> np.record:
    """A fresh record of ``dtype`` (every field zero) with ``values`` set; it views its own 1-element array."""
    rec = np.zeros(1, dtype=dtype)[0]
    for name, value in values.items():
        if name not in dtype.names:
            raise KeyError(f"{name!r} is not a field of the record: allowed {', '.join(dtype.names)}")
        rec[name] = value
    return rec


def record_array(rec: np.record) -> np.ndarray:
    """The 1-element array a record of :func:`new_record` views: what the kernels' tuples carry (numba
    takes an array argument at a tenth of a record's cost) and read as ``a[0].field``."""
    arr = rec.base
    if not (isinstance(arr, np.ndarray) and arr.shape == (1,) and arr.dtype == rec.dtype):
        raise TypeError("record_array needs a record of new_record (a view of a 1-element record array)")
    return arr
