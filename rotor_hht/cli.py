"""``rotor-hht``: the command line, a thin layer over the library calls.

Subcommands are registered by each module's ``register(subparsers)``:
``rotor_hht.cli_sim`` (modal, simulate, config, bench), ``rotor_hht.cli_monitor``
(figures, analyze, bench-hht), ``rotor_hht.cli_bag`` (bag, bench-mcap, bench-offline),
``rotor_hht.cli_ros`` (run, record, play), ``rotor_hht.benchmarks.ros_bench`` (bench-ros),
``rotor_hht.benchmarks.fleet_bench`` (bench-fleet),
``rotor_hht.cli_runup`` (runup), ``rotor_hht.cli_sweep`` (sweep, bench-sweep),
``rotor_hht.cli_evaluate`` (evaluate, tune-detector, evaluate-onset, imf-stability) and
``rotor_hht.cli_import`` (import).

A subcommand module that does not import (a broken installation) is an error naming it (exit
status 1), never a command silently missing from the list.

Errors: a bad input (configuration value, option, file, recording) and a diverged
simulation end the command with one line ``rotor-hht: error: ...`` on stderr and exit
status 2, never a traceback (set ``ROTOR_HHT_DEBUG=1`` to see the traceback); Ctrl-C
exits with 130.
"""
from __future__ import annotations

import importlib
import os
import sys

from rotor_hht import __version__
from rotor_hht.cli_checks import Parser

_MODULES = ("rotor_hht.cli_sim", "rotor_hht.cli_monitor", "rotor_hht.cli_bag", "rotor_hht.cli_ros",
            "rotor_hht.benchmarks.ros_bench", "rotor_hht.cli_runup", "rotor_hht.cli_sweep",
            "rotor_hht.cli_evaluate", "rotor_hht.cli_import", "rotor_hht.cli_layout",
            "rotor_hht.benchmarks.fleet_bench")


def build_parser() -> Parser:
    parser = Parser(prog="rotor-hht", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"rotor-hht {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in _MODULES:
        try:
            mod = importlib.import_module(name)
        except ImportError as exc:    # a broken installation: no command may go missing unsaid
            raise CommandModuleError(f"the command module {name} cannot be imported ({type(exc).__name__}: "
                                     f"{exc}): reinstall rotor_hht (pip install -e .)") from exc
        mod.register(sub)
    return parser


class CommandModuleError(ImportError):
    """A subcommand module of :data:`_MODULES` that does not import; the message names it."""


def _message(exc: BaseException) -> str:
    """One line: ``file: reason`` for OS errors; a multi-line message (e.g. a YAML parser's) joined by '; '."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        return f"{exc.filename}: {exc.strerror}"
    text = str(exc) or type(exc).__name__
    return "; ".join(ln.strip() for ln in text.splitlines() if ln.strip())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["--version"]:          # without importing every subcommand
        print(f"rotor-hht {__version__}")
        return 0
    try:
        parser = build_parser()
    except CommandModuleError as exc:
        if os.environ.get("ROTOR_HHT_DEBUG"):
            raise
        print(f"rotor-hht: error: {exc}", file=sys.stderr)
        return 1
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:             # --help (0) or a bad argument (2, one line already printed)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("rotor-hht: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError, RuntimeError) as exc:   # ConfigError, CliError, McapError are ValueErrors
        diverged = sys.modules.get("rotor_sim_node.model.newmark")
        if os.environ.get("ROTOR_HHT_DEBUG") or (
                isinstance(exc, RuntimeError) and not (diverged and isinstance(exc, diverged.SimulationDiverged))):
            raise
        print(f"rotor-hht: error: {_message(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
