"""Compare two versions of the monitor window by window on the reference bags (a speed change must not move a value).

    PYTHONPATH=OLD_TREE python scripts/feature_identity.py dump old.pkl      # run from OLD_TREE
    PYTHONPATH=NEW_TREE python scripts/feature_identity.py dump new.pkl      # run from NEW_TREE
    python scripts/feature_identity.py compare old.pkl new.pkl

``dump`` analyses every ``bags/*.mcap`` serially (``run_mcap(..., workers=1)``) with the code on the
path and stores per window every WindowResult field but ``processing_s`` (features, scores, decision,
hysteresis level, HHS, orders, zones ...), the events and counters, a digest of every message the node
would publish, and the ``analyze_mcap`` report without its timings. ``compare`` checks that every float
agrees within 1e-9 relative or 1e-12 absolute and everything else exactly, and prints the largest
difference; it exits 1 on the first mismatch.
"""
from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import math
import pickle
import sys

import numpy as np


def dump(path: str) -> None:
    from hht_monitor_node.analyze_mcap import analyze_mcap
    from hht_monitor_node.offline import run_mcap
    from hht_monitor_node.results_mcap import encode_result, output_messages
    out = {}
    for bag in sorted(glob.glob("bags/*.mcap")):
        run = run_mcap(bag, workers=1)
        res = [{f.name: getattr(r, f.name) for f in dataclasses.fields(r) if f.name != "processing_s"}
               for r in run.results]
        for o in run.outputs:
            for r in (o.result, o.last):
                if r is not None:
                    r.processing_s = 0.0
        msgs = b"".join(encode_result(tn, f) for o in run.outputs for _, tn, f in output_messages(o))
        rep = analyze_mcap(bag, None, figures=False, summary=True, workers=1)
        rep.pop("timing")
        for w in rep["windows"]:
            w.pop("processing_s")
        out[bag] = {"results": res, "events": [e.as_dict() for e in run.pipeline.events],
                    "counts": dict(run.pipeline.event_counts), "outputs_counts": [o.counts for o in run.outputs],
                    "messages": hashlib.sha1(msgs).hexdigest(), "report": json.dumps(rep, indent=1)}
    with open(path, "wb") as f:
        pickle.dump(out, f)
    print("windows per bag:", {k: len(v["results"]) for k, v in out.items()})


class _Cmp:
    def __init__(self):
        self.n = self.differ = 0
        self.rel = self.abs = 0.0
        self.where = None

    def __call__(self, x, y, path=()):
        if isinstance(x, dict):
            assert isinstance(y, dict) and set(x) == set(y), (path, set(x) ^ set(y))
            for k in x:
                self(x[k], y[k], path + (k,))
        elif isinstance(x, (list, tuple)):
            assert len(x) == len(y), path
            for i, (p, q) in enumerate(zip(x, y)):
                self(p, q, path + (i,))
        elif isinstance(x, np.ndarray):
            assert x.shape == y.shape and x.dtype == y.dtype, path
            if x.dtype.kind in "fc":
                for p, q in zip(x.ravel().tolist(), y.ravel().tolist()):
                    self(p, q, path)
            else:
                assert np.array_equal(x, y), path
        elif isinstance(x, (float, complex)):
            self.n += 1
            if isinstance(x, float) and math.isnan(x):
                assert math.isnan(y), path
                return
            d = abs(x - y)
            rel = d / max(abs(x), abs(y)) if d else 0.0
            self.differ += bool(d)
            self.abs = max(self.abs, d)
            if d > 1e-12 and rel > self.rel:
                self.rel, self.where = rel, path
            assert d <= 1e-12 or rel <= 1e-9, (path, x, y)
        else:
            assert x == y, (path, x, y)


def compare(a_path: str, b_path: str) -> None:
    with open(a_path, "rb") as fa, open(b_path, "rb") as fb:
        a, b = pickle.load(fa), pickle.load(fb)
    c = _Cmp()
    try:
        c(a, b)
    except AssertionError as exc:
        print(f"MISMATCH: {exc}")
        sys.exit(1)
    print(f"{c.n} floats compared, {c.differ} differ; largest relative difference (of those > 1e-12 apart) "
          f"{c.rel:.3g} at {c.where}; largest absolute difference {c.abs:.3g}; everything else identical")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "dump":
        dump(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
