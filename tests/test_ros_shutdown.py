"""A shutdown that always ends (msgs_util.signals): the watchdog, a second signal, and both nodes
stopped together again and again.

The watchdog tests need no ROS: a child process installs ``StopSignals``, is stopped by a signal
and then hangs the way a blocked middleware call does -- holding the interpreter lock in C (a
regular expression that backtracks for hours), or sleeping in Python. Whatever the hang, the
process must end by itself with the documented code: 0 once the node's own cleanup was done,
1 when it was cut short.
"""
from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import pytest
from ros_harness import ROOT, run_scenario

_CHILD = textwrap.dedent("""
    import os, re, signal, sys, time
    sys.path.insert(0, {root!r})
    from msgs_util import signals as S
    stop = S.StopSignals.install("child", timeout_s=0.5)
    stop.enter(S.RUNNING)
    print("ready", flush=True)
    while not stop.stopped:
        time.sleep(0.01)
    stop.enter(getattr(S, {phase!r}))
    print("stopping", flush=True)
    if {hang!r} == "gil":
        re.match(r"(a+)+$", "a" * 64 + "b")       # holds the interpreter lock for ages
    elif {hang!r} == "python":
        while True:
            time.sleep(0.05)
    else:
        stop.enter(S.DONE)
    print("finished", flush=True)
""")


def _child(phase: str, hang: str, sig=signal.SIGTERM) -> tuple[int, str, str]:
    code = _CHILD.format(root=str(ROOT), phase=phase, hang=hang)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    p.send_signal(sig)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        raise AssertionError(f"the process did not end: {err}") from None
    return p.returncode, out, err


@pytest.mark.parametrize("phase,code", [("DONE", 0), ("CLEANING", 1)])
def test_watchdog_ends_a_hang_that_holds_the_interpreter(phase, code):
    """The POSIX timer's own thread ends the process: no Python code can run during this hang."""
    rc, out, err = _child(phase, "gil")
    assert rc == code, (rc, out, err)
    assert "stopping" in out and "finished" not in out


@pytest.mark.parametrize("phase,code", [("DONE", 0), ("CLEANING", 1)])
def test_watchdog_ends_a_hang_in_python(phase, code):
    rc, out, err = _child(phase, "python")
    assert rc == code and "finished" not in out, (rc, out, err)
    assert f"shutdown did not finish within 0.5 s ({phase.lower()}): exiting with {code}" in err


def test_clean_stop_is_exit_0_without_message():
    rc, out, err = _child("CLEANING", "none", signal.SIGINT)
    assert rc == 0 and "finished" in out and "exiting with" not in err, (rc, out, err)


def test_second_signal_ends_at_once():
    """A later second signal does not wait for the watchdog (0.5 s here, the test waits 1.2 s between
    the signals: the message says which ended it)."""
    code = _CHILD.format(root=str(ROOT), phase="CLEANING", hang="python").replace("timeout_s=0.5", "timeout_s=30")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    p.send_signal(signal.SIGINT)
    assert p.stdout.readline().strip() == "stopping"
    p.send_signal(signal.SIGINT)                     # the same request (within REPEAT_S): ignored
    time.sleep(1.2)
    assert p.poll() is None
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 1 and "SIGTERM again: exiting with 1" in err, (p.returncode, err)


_IMPORTING = textwrap.dedent("""
    import os, signal, sys, threading, time
    sys.path.insert(0, {root!r})
    sys.path.insert(0, {mods!r})
    from msgs_util import signals as S
    stop = S.StopSignals.install("child", timeout_s=30)
    stop.enter(S.RUNNING)
    threading.Thread(target=__import__, args=("slowmod",)).start()   # holds slowmod's module lock 1 s
    time.sleep(0.2)
    before = set(sys.modules)
    threading.Timer(0.3, os.kill, (os.getpid(), signal.{sig})).start()
    import slowmod                      # waits for that lock in importlib when the signal arrives
    print("imported", stop.stopped, sorted(set(sys.modules) - before - {{"slowmod"}}), flush=True)
""")


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_during_an_import_that_waits_for_a_module_lock(tmp_path, sig):
    """The handler runs inside importlib's lock acquisition; an import in it made the waiting import fail
    with a KeyError (importlib's table of blocked threads lost the entry), and the node ended with 1.
    The import completes, the stop is requested, and the handler loaded no module."""
    (tmp_path / "slowmod.py").write_text("import time\ntime.sleep(1.0)\n")
    code = _IMPORTING.format(root=str(ROOT), mods=str(tmp_path), sig=sig)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "Traceback" not in p.stderr, (p.returncode, p.stderr)
    assert p.stdout.strip() == "imported True []", p.stdout


@pytest.mark.ros
def test_both_nodes_stopped_together_thirty_times():
    """30 pairs (fake simulator, real monitor recording to MCAP), SIGINT and SIGTERM alternating, sent to
    both processes of a pair at once: none hangs, every exit code is 0, no traceback, every recording
    closed with its summary."""
    r = run_scenario("shutdown", "--cycles", "30", "--parallel", "3", timeout=600)
    assert r["_rc"] == 0, r["_stderr"][-4000:]
    cycles = r["cycles"]
    assert len(cycles) == 30 and {c["signal"] for c in cycles} == {"SIGINT", "SIGTERM"}
    assert all(c["had_data"] for c in cycles), [c["k"] for c in cycles if not c["had_data"]]
    bad = [c for c in cycles if c["hung"] or c["rc"] != {"sim": 0, "mon": 0} or c["traceback"]]
    assert not bad, (bad, r["_stderr"][-4000:])
    assert all(c["recording"] == {"has_summary": True, "truncated": False} for c in cycles), cycles


def test_a_signal_after_the_end_of_the_node_is_harmless():
    """After run_node's cleanup the handlers are SIG_IGN: the interpreter's finalization would otherwise put
    SIG_DFL back, and a second Ctrl-C arriving then (two SIGINTs 50 ms apart) would kill the process."""
    code = textwrap.dedent(f"""
        import sys, time
        sys.path.insert(0, {str(ROOT)!r})
        from msgs_util import signals as S
        stop = S.StopSignals.install("child", timeout_s=30)
        stop.enter(S.RUNNING)
        stop.ignore()
        print("ignored", flush=True)
        time.sleep(0.5)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ignored"
    p.send_signal(signal.SIGINT)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0 and "Traceback" not in err, (p.returncode, err)


@pytest.mark.parametrize("argv, own, ros", [
    (["prog"], [], []),
    (["prog", "--rotors", "3"], ["--rotors", "3"], []),
    (["prog", "-h", "--ros-args", "-p", "a:=1"], ["-h"], ["--ros-args", "-p", "a:=1"]),
    (["prog", "--ros-args", "-r", "__ns:=/r1", "--ros-args"], [], ["--ros-args", "-r", "__ns:=/r1", "--ros-args"]),
])
def test_own_and_ros_arguments_split_at_the_first_ros_args(argv, own, ros):
    from msgs_util.signals import split_ros_args
    assert split_ros_args(argv) == (own, ros)
    assert split_ros_args(tuple(argv)) == (own, ros)
