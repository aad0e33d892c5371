"""The simulator benchmark's peak memory is its child's own, not the benchmark process's.

Linux keeps ``ru_maxrss`` across fork and exec, so a child started by a large parent reports at
least the parent's resident size (checked here directly, as the yardstick); the benchmark's child
reads ``VmHWM`` of its own address space instead.
"""
import subprocess
import sys

import numpy as np
import pytest

from rotor_hht.benchmarks.sim_bench import _child

BIG_MB = 600


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/status is Linux's")
def test_child_peak_is_not_the_parents():
    alone = _child("imports")
    big = np.ones(BIG_MB * 1024 * 1024 // 8)        # touched: resident in this process
    try:
        inherited = float(subprocess.run(
            [sys.executable, "-c", "import resource; print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)"],
            capture_output=True, text=True, check=True).stdout)
        assert inherited >= BIG_MB                    # the effect the benchmark has to avoid
        with_big_parent = _child("imports")
    finally:
        del big
    assert 20.0 < alone < BIG_MB / 2                 # the imports of the model: tens to a few hundred MB
    assert abs(with_big_parent - alone) < 0.1 * alone
