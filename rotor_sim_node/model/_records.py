"""Named records for the numba kernels' parameters and scalar state (instead of magic-index arrays).

A record is one element of a numpy structured array with the ``np.record`` type, so both Python and
the kernels read and write it by field name (``rub.clearance``, ``ub.omega``), and a kernel's write
reaches the array the record views (numba passes a record by reference). Groups of arrays and
records travel as namedtuples (``newmark.LocalForces.kernel_args``, the integrators' records in
``_kernels``, ``_dense_kernels``, ``_reduced_kernels``, ``_varspeed_kernels``): one argument per
group, so a new field touches the record and the code that reads it, not every kernel signature.
"""
from __future__ import annotations

import numpy as np

__all__ = ["record_dtype", "new_record"]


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
