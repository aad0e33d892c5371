"""Per-machine baseline: the first N windows of a machine (or a stored baseline), and how far each later window
has moved from it.

    b = Baseline(n_windows=8)              # learns from the first 8 decided windows
    r = b.update(z, names, mode)           # {"state": "learning 3/8" | "ready" | "off", "change": ..., ...}
    b.as_dict() / Baseline.from_dict(d)    # store it, start a later run from it
    save_baseline(b, path) / load_baseline(path)   # the same as a JSON file

Plants judge a machine against itself as much as against a class: a rotor whose 2X doubles is
worth a look whatever the class says. The baseline is the mean ``m_i`` and standard deviation
``s_i`` of each standardised feature ``z_i`` (the novelty model's, :mod:`.novelty`) over the
first ``n_windows`` windows that got a decision; each later window's **change** is the RMS of
``(z_i - m_i) / max(s_i, SIGMA_MIN)`` over the features, ``largest`` the feature that moved most
(with its signed change). SIGMA_MIN (0.25, a quarter of the spread of the tuning windows) keeps a
feature that was constant in the baseline from turning rounding into a large change. About 1 is
the baseline's own scatter; the indicator is reported next to the decision, it does not make one.
A baseline holds one channel mode; a window of another mode reports no change (and says why).

A stored baseline (the JSON of :func:`save_baseline`: ``rotor-hht analyze FILE --save-baseline
B.json`` writes the one a recording's first windows give) starts a later run from it: the node's
``baseline_file`` parameter, ``rotor-hht analyze --baseline B.json`` (or ``baseline_file`` in its
``--config``). Every window is then compared with it from the first, and its report says
``"source": "stored"`` (``"learned"`` for one learned in the run).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from msgs_util.errors import fail

__all__ = ["SIGMA_MIN", "Baseline", "load_baseline", "save_baseline"]

SIGMA_MIN = 0.25


class Baseline:
    """The baseline of one machine (see the module notes)."""

    def __init__(self, n_windows: int = 8):
        if isinstance(n_windows, bool) or not isinstance(n_windows, int) or n_windows < 0:
            fail("baseline_windows", n_windows, "an integer >= 0 (0: no baseline)")
        self.n_windows = n_windows
        self.names: tuple = ()
        self.mode = ""
        self._rows: list = []
        self.mean: np.ndarray | None = None
        self.std: np.ndarray | None = None
        self.source = "learned"

    @property
    def ready(self) -> bool:
        return self.mean is not None

    def __repr__(self) -> str:
        """The whole state (two baselines with the same windows have the same repr)."""
        def arr(a):
            return None if a is None else [float(x) for x in a]
        return (f"Baseline(n_windows={self.n_windows}, mode={self.mode!r}, names={self.names!r}, "
                f"rows={[arr(r) for r in self._rows]!r}, mean={arr(self.mean)!r}, std={arr(self.std)!r})")

    def update(self, z, names, mode: str, window_mode: str | None = None) -> dict:
        """Add a decided window's standardised features (while learning) or measure its change. ``z`` and
        ``names`` are standardised as the baseline's ``mode`` does; ``window_mode`` is the mode the window was
        decided in (default ``mode``): a window of another mode is compared on the baseline's features (a
        machine whose torsion starts to respond has changed), never learned from."""
        if self.n_windows == 0 and not self.ready:
            return {"state": "off"}
        z = np.asarray(z, dtype=float)
        window_mode = mode if window_mode is None else window_mode
        if not self.ready:
            if window_mode != mode or (self._rows and (tuple(names) != self.names or mode != self.mode)):
                return {"state": f"learning {len(self._rows)}/{self.n_windows}",
                        "note": f"window of mode {window_mode!r} not taken: the baseline is of mode "
                                f"{self.mode or mode!r}"}
            self.names, self.mode = tuple(names), mode
            self._rows.append(z)
            if len(self._rows) >= self.n_windows:
                a = np.array(self._rows)
                self.mean, self.std = a.mean(axis=0), a.std(axis=0)
                self._rows = []
                return {"state": "ready", "source": self.source, "windows": self.n_windows}
            return {"state": f"learning {len(self._rows)}/{self.n_windows}"}
        if tuple(names) != self.names or mode != self.mode:
            return {"state": "ready", "source": self.source, "change": None,
                    "note": f"window of mode {mode!r}: the baseline is of mode {self.mode!r}"}
        d = (z - self.mean) / np.maximum(self.std, SIGMA_MIN)
        i = int(np.argmax(np.abs(d)))
        out = {"state": "ready", "source": self.source, "change": round(float(math.sqrt(float(np.mean(d * d)))), 3),
               "largest": self.names[i], "largest_change": round(float(d[i]), 2)}
        if window_mode != self.mode:
            out["note"] = f"window of mode {window_mode!r} compared on the {self.mode!r} baseline's features"
        return out

    def as_dict(self) -> dict:
        if not self.ready:
            fail("baseline", f"learning ({len(self._rows)} of {self.n_windows} windows)",
                 "a baseline that is ready (all its windows seen) to be stored")
        return {"mode": self.mode, "features": list(self.names), "windows": self.n_windows,
                "mean": [round(float(x), 6) for x in self.mean], "std": [round(float(x), 6) for x in self.std]}

    def report(self) -> dict:
        """Where the baseline stands at the end of a run: ``state`` (ready / learning k/n / off), ``source`` and,
        when ready, the stored form (:meth:`as_dict`), which ``save_baseline`` writes."""
        if self.ready:
            return {"state": "ready", "source": self.source, **self.as_dict()}
        if self.n_windows == 0:
            return {"state": "off", "source": self.source}
        return {"state": f"learning {len(self._rows)}/{self.n_windows}", "source": self.source}

    @classmethod
    def from_dict(cls, data: dict) -> "Baseline":
        """A ready baseline from :meth:`as_dict`'s form (one error naming what is wrong)."""
        if not isinstance(data, dict) or not {"mode", "features", "mean", "std"} <= set(data):
            fail("baseline", type(data).__name__, "a mapping with mode, features, mean and std (a stored baseline)")
        names, mean, std = tuple(data["features"]), np.asarray(data["mean"], float), np.asarray(data["std"], float)
        if not names or not all(isinstance(n, str) for n in names):
            fail("baseline.features", list(names), "a non-empty list of feature names")
        if mean.ndim != 1 or std.ndim != 1 or not (len(names) == mean.size == std.size) \
                or not (np.all(np.isfinite(mean)) and np.all(np.isfinite(std)) and np.all(std >= 0)):
            fail("baseline.mean/std", (mean.size, std.size), f"{len(names)} finite numbers each, std >= 0")
        windows = data.get("windows", 1)
        if isinstance(windows, bool) or not isinstance(windows, int) or windows < 1:
            fail("baseline.windows", windows, "the number of windows it was learned from, an integer >= 1")
        b = cls(windows)
        b.names, b.mode, b.mean, b.std, b.source = names, str(data["mode"]), mean, std, "stored"
        return b


def load_baseline(path, name: str = "baseline_file") -> dict:
    """The stored baseline of a JSON file (:func:`save_baseline`), validated (:meth:`Baseline.from_dict`);
    ValueError naming ``name``, the path and what is wrong."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        fail(name, str(path), "an existing JSON file written by rotor-hht analyze --save-baseline")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        fail(name, str(path), f"a readable JSON file of a stored baseline ({type(exc).__name__}: {exc})")
    try:
        Baseline.from_dict(data)
    except ValueError as exc:
        fail(name, str(path), f"a stored baseline ({exc})")
    return data


def save_baseline(baseline: Baseline, path) -> Path:
    """Write a ready baseline as JSON (a temporary file in the same folder, renamed when complete, so that a
    failure leaves nothing partial; the user's umask applies)."""
    data = baseline.as_dict()
    p = Path(path)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p
