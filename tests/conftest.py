"""Shared pytest set-up: tests marked ``ros`` skip cleanly where ROS 2 cannot run safely.

A ``ros`` test needs rclpy and the right to make a private network namespace
(``unshare -n``); every ROS 2 process it starts runs inside one (see
``tests/ros_harness.py``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

_TESTS = Path(__file__).resolve().parent
for _p in (_TESTS, _TESTS.parent):       # the harness; the source tree (also without an install)
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))


def pytest_collection_modifyitems(config, items):
    ros_items = [item for item in items if item.get_closest_marker("ros")]
    if not ros_items:
        return
    from ros_harness import ros_skip_reason

    reason = ros_skip_reason()
    if reason:
        skip = pytest.mark.skip(reason=f"ROS 2 test: {reason}")
        for item in ros_items:
            item.add_marker(skip)
