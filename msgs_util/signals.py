"""Stop a ROS 2 node on SIGINT / SIGTERM: no traceback, a bounded shutdown, one runner for every node.

No ROS is imported here: :func:`run_node` gets the ``rclpy`` module from its caller.

**The first signal** only sets :attr:`StopSignals.stopped`. rclpy's own handlers would shut the
context down at once, so that whatever the node still does (closing a recording, its last log
lines) ran without a context ("publisher's context is invalid") and a second Ctrl-C raised
KeyboardInterrupt in the middle of it. The nodes therefore start rclpy with
``SignalHandlerOptions.NO``; the spin loop (``spin_once`` with a short timeout) sees the flag, the
node cleans up while the context is valid, then rclpy shuts down. Exit code 0.

**Early**: the executables (``python -m rotor_sim_node``, the ``rotor_sim_node`` entry point and
``lib/rotor_hht/rotor_sim_node``; likewise the monitor) install the handlers before the heavy
imports (rclpy, numpy, numba): a Ctrl-C while they load ends the process at once with exit 0,
without a traceback (there is nothing to clean up yet). Only the interpreter's own start (some
30 ms, before any code of the project runs) is outside.

**Bounded**: the middleware's teardown can block (Fast DDS was seen to hang in ``destroy_node``
when two nodes were stopped at the same moment), and rclpy holds the interpreter lock in that
call, so neither a Python signal handler nor a Python thread can run. From the first signal
(or the start of the cleanup, when the node ends by itself) a watchdog gives the process
:data:`SHUTDOWN_TIMEOUT_S`: a Python thread ends it with ``os._exit`` and a message; if the
interpreter lock is held, a POSIX timer whose own thread calls ``_exit`` (no Python involved)
ends it :data:`BACKSTOP_S` later (faulthandler prints the stacks just before). A second signal
ends the process at once; one within :data:`REPEAT_S` of the first counts as the same request
(a terminal's Ctrl-C reaches the whole process group, and a launcher may forward it too).

**Nothing is imported in a handler**: a signal that arrives while the main thread is importing a
module (a lazy import in a callback, say) can run the handler inside ``importlib``'s module-lock
acquisition (every time when that lock is held by another thread and the import waits), and an import there replaces and removes the thread's entry in
importlib's table of blocked threads, so the interrupted import fails with a ``KeyError`` (the
node then ended with exit 1 and a traceback). ``faulthandler`` and the timer's ``ctypes`` are
therefore loaded when the handlers are installed.

**Exit code of a forced end** (watchdog or second signal): 0 when the node had not started
running yet or had finished its own cleanup (recording closed, last log lines out) and only the
middleware's teardown was cut short -- nothing of the node's is lost, and the other participants
see it leave by its lease; 1 when the node's own cleanup was cut short (e.g. a recording without
its summary: every complete chunk is still readable, ``rotor-hht bag recover``).
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time

__all__ = ["StopSignals", "run_node", "SHUTDOWN_TIMEOUT_S", "BACKSTOP_S", "REPEAT_S",
           "LOADING", "STARTING", "RUNNING", "CLEANING", "DONE"]

#: seconds from the stop request to the forced end of a cleanup that hangs
SHUTDOWN_TIMEOUT_S = 4.0
#: the interpreter-independent timer fires this much later (if the Python watchdog could not run)
BACKSTOP_S = 1.0
#: a second signal within this many seconds of the first is the same request
REPEAT_S = 1.0

#: phases of a node's life: LOADING (the modules; a signal ends the process at once, exit 0: nothing
#: to clean up yet), STARTING (rclpy.init, the node's constructor), RUNNING, CLEANING (the node's own
#: cleanup), DONE (only the middleware's teardown left). A forced end gives 1 in RUNNING and CLEANING.
LOADING, STARTING, RUNNING, CLEANING, DONE = "loading", "starting", "running", "cleaning", "done"


class _ExitTimer:
    """A POSIX timer (CLOCK_MONOTONIC, SIGEV_THREAD) whose notification calls libc ``_exit(code)``.

    glibc runs the notification in a thread of its own, which never touches the interpreter, so
    the process ends even while another thread holds the interpreter lock in a blocked C call.
    Linux/glibc only; :meth:`arm` returns False where :meth:`prepare` could not set it up."""

    def __init__(self):
        self._timer = None
        self._lib = None

    def prepare(self) -> None:
        """Load ctypes and look up the libc calls now, not in a signal handler (see the module notes)."""
        if sys.platform == "linux" and self._lib is None:
            try:
                self._setup()
            except (OSError, AttributeError, TypeError, ValueError):
                pass

    def _setup(self):
        import ctypes

        lib = ctypes.CDLL(None, use_errno=True)
        sigval = type("sigval", (ctypes.Union,), {"_fields_": [("sival_int", ctypes.c_int),
                                                                ("sival_ptr", ctypes.c_void_p)]})
        thread = type("thread", (ctypes.Structure,), {"_fields_": [("function", ctypes.c_void_p),
                                                                   ("attribute", ctypes.c_void_p)]})
        pad = (64 - ctypes.sizeof(sigval) - 2 * ctypes.sizeof(ctypes.c_int)) // ctypes.sizeof(ctypes.c_int)
        union = type("un", (ctypes.Union,), {"_fields_": [("pad", ctypes.c_int * pad), ("thread", thread)]})
        event = type("sigevent", (ctypes.Structure,), {"_fields_": [
            ("value", sigval), ("signo", ctypes.c_int), ("notify", ctypes.c_int), ("un", union)]})
        timespec = type("timespec", (ctypes.Structure,), {"_fields_": [("sec", ctypes.c_long),
                                                                       ("nsec", ctypes.c_long)]})
        itimerspec = type("itimerspec", (ctypes.Structure,), {"_fields_": [("interval", timespec),
                                                                           ("value", timespec)]})
        self._ct, self._event, self._itimerspec, self._lib = ctypes, event, itimerspec, lib

    def arm(self, deadline: float, code: int) -> bool:
        """(Re)arm: ``_exit(code)`` at ``time.monotonic()`` == ``deadline``; False without :meth:`prepare`
        having found the libc calls (it is called from a signal handler, so it imports nothing)."""
        if sys.platform != "linux" or self._lib is None:
            return False
        try:
            ct, lib = self._ct, self._lib
            self.disarm()
            ev = self._event()
            ev.notify = 2                                          # SIGEV_THREAD
            ev.value.sival_int = int(code)
            ev.un.thread.function = ct.cast(lib._exit, ct.c_void_p).value
            timer = ct.c_void_p()
            if lib.timer_create(1, ct.byref(ev), ct.byref(timer)) != 0:   # CLOCK_MONOTONIC
                return False
            spec = self._itimerspec()
            sec, frac = divmod(max(deadline, time.monotonic() + 1e-3), 1.0)
            spec.value.sec, spec.value.nsec = int(sec), int(frac * 1e9)
            if lib.timer_settime(timer, 1, ct.byref(spec), None) != 0:     # TIMER_ABSTIME
                lib.timer_delete(timer)
                return False
            self._timer = timer
            return True
        except (OSError, AttributeError, TypeError, ValueError):
            return False

    def disarm(self) -> None:
        if self._timer is not None:
            self._lib.timer_delete(self._timer)
            self._timer = None


class StopSignals:
    """Handlers for ``signals`` (see the module notes): the first sets :attr:`stopped` (and
    :attr:`signum`) and starts the watchdog; a second one ends the process at once.

    ``timeout_s=None``: no watchdog and later signals are ignored (a launcher that stops its
    children itself). :meth:`install` gives the process-wide instance (created once, early)."""

    _installed: "StopSignals | None" = None

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM), *, prog: str = "",
                 timeout_s: float | None = SHUTDOWN_TIMEOUT_S):
        self.prog = prog or os.path.basename(sys.argv[0] or "python")
        self.timeout_s = timeout_s
        self.stopped = False
        self.signum: int | None = None
        self.phase = LOADING
        self.deadline: float | None = None
        self._first_at: float | None = None
        self._armed = threading.Event()
        self._timer = _ExitTimer()
        self._timer.prepare()
        self._previous = {s: signal.signal(s, self._handle) for s in signals}

    @classmethod
    def install(cls, prog: str = "", timeout_s: float | None = SHUTDOWN_TIMEOUT_S) -> "StopSignals":
        """The process's instance: installed by the first call (an executable's first lines), returned after."""
        if cls._installed is None:
            cls._installed = cls(prog=prog, timeout_s=timeout_s)
        elif prog:
            cls._installed.prog = prog
        return cls._installed

    # ------------------------------------------------------------------ state

    @property
    def exit_code(self) -> int:
        """The code of a forced end now: 1 while the node runs or cleans up, else 0."""
        return 1 if self.phase in (RUNNING, CLEANING) else 0

    def enter(self, phase: str) -> None:
        """The node is now in ``phase`` (STARTING, RUNNING, CLEANING, DONE); CLEANING starts the watchdog."""
        self.phase = phase
        if phase in (CLEANING, DONE):
            self.arm()
        if self.deadline is not None and self.timeout_s is not None:
            self._timer.arm(self.deadline + BACKSTOP_S, self.exit_code)

    def arm(self) -> None:
        """Start the watchdog (once): the process ends at most :attr:`timeout_s` from now."""
        if self.timeout_s is None or self.deadline is not None:
            return
        self.deadline = time.monotonic() + self.timeout_s
        if not self._timer.arm(self.deadline + BACKSTOP_S, self.exit_code):
            try:                         # no POSIX timer: faulthandler's thread exits (code 1)
                faulthandler.dump_traceback_later(self.timeout_s + BACKSTOP_S, exit=True)
            except (RuntimeError, ValueError, OSError):
                pass
        else:
            try:                         # where it hung, if the interpreter lock is held
                faulthandler.dump_traceback_later(self.timeout_s + BACKSTOP_S / 2, exit=False)
            except (RuntimeError, ValueError, OSError):
                pass
        threading.Thread(target=self._watch, name="shutdown-watchdog", daemon=True).start()

    def _watch(self) -> None:
        while (left := self.deadline - time.monotonic()) > 0:
            time.sleep(min(left, 0.1))
        self._exit(f"shutdown did not finish within {self.timeout_s:g} s ({self.phase})")

    def _exit(self, why: str) -> None:
        code = self.exit_code
        try:
            sys.stdout.flush()
            if why:
                sys.stderr.write(f"[WARN] [{self.prog}]: {why}: exiting with {code}\n")
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        os._exit(code)

    # ------------------------------------------------------------------ signals

    def _handle(self, signum, frame) -> None:
        now = time.monotonic()
        if self.stopped or self.phase == DONE:
            if self.timeout_s is None or (self._first_at is not None and now - self._first_at < REPEAT_S):
                return                   # the same request again (or a launcher that does its own stopping)
            self._exit(f"{signal.Signals(signum).name} again")
        self.stopped, self.signum, self._first_at = True, signum, now
        if self.phase == LOADING and self.timeout_s is not None:
            self._exit("")               # still importing: nothing to clean up
        self.arm()

    def ignore(self) -> None:
        """From now on these signals do nothing: everything is done and the process exits (the interpreter's
        finalization would put SIG_DFL back, and a late second Ctrl-C would kill it; the watchdog still
        bounds the exit)."""
        for s in self._previous:
            signal.signal(s, signal.SIG_IGN)
        self.phase = DONE

    def restore(self) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)
        self._previous = {}


def split_ros_args(argv) -> tuple[list[str], list[str]]:
    """``argv`` (the program's name first) as (the program's own arguments, ``--ros-args`` and all after it)."""
    argv = list(argv)
    k = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return argv[1:k], argv[k:]


def run_node(rclpy, make_node, *, prog: str, argv=None, errors=None, body=None) -> int:
    """The Jazzy pattern every executable of rotor_hht follows; returns the exit code.

    ``rclpy`` is the module (its ``signals``, ``executors`` and ``impl`` submodules imported by the
    caller). ``make_node()`` builds the node; ``errors`` maps exception classes raised while
    building or spinning to ``(exit code, text)`` (printed as ``prog: error: text: exc``).
    ``body(node, stop) -> int`` runs the node (default: spin until a signal, or until
    ``node.done`` -- a Future -- is done). Then ``node.close()`` if it has one (the node's own
    cleanup), ``destroy_node`` and rclpy's shutdown, bounded as the module notes say.
    """
    stop = StopSignals.install(prog)
    stop.enter(STARTING)
    rcl_error = rclpy.impl.implementation_singleton.rclpy_implementation.RCLError
    try:
        rclpy.init(args=argv, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    except rcl_error as exc:                   # e.g. a params file that does not parse
        print(f"{prog}: error: cannot start ROS 2: {str(exc).strip()}", file=sys.stderr)
        return 2
    errors = tuple((errors or {}).items())
    node = None
    code = 0
    try:
        node = make_node()
        stop.enter(RUNNING)
        if body is not None:
            code = int(body(node, stop) or 0)
        else:
            done = getattr(node, "done", None)
            while rclpy.ok() and not stop.stopped and not (done is not None and done.done()):
                rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except rcl_error:
        if rclpy.ok():
            raise
        # the context was shut down while a callback was publishing: a clean stop
    except Exception as exc:
        for cls, (c, text) in errors:
            if isinstance(exc, cls):
                print(f"{prog}: error: {text}: {exc}", file=sys.stderr)
                code = c
                break
        else:
            raise
    finally:
        stop.enter(CLEANING)
        try:
            if node is not None and callable(getattr(node, "close", None)):
                node.close()
        finally:
            stop.enter(DONE)               # from here on only the middleware's teardown
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
            stop.ignore()
    return code
