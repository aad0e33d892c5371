"""Shared checks of command-line arguments: one clear error per bad input.

Every check raises :class:`CliError` (a ``ValueError``) whose message names the option
or file, the value and what is allowed; ``rotor_hht.cli.main`` prints it as
``rotor-hht: error: ...`` and exits with status 2, without a traceback. The ``*_arg``
factories are argparse ``type=`` callables, so a bad number is refused while the
arguments are parsed (exit 2, one line, by :class:`Parser`), before any work starts.

Output rules (the same for every command):

* ``--out FILE`` names a file: it must not be an existing folder, its folder must exist
  (nothing is created silently) and take files (a file is created there and removed again
  before any work, so that a place such as /proc fails at once, not after the work), and
  its suffix must be one the command writes. Files are written to a temporary name in the
  same folder and renamed when complete (:func:`atomic_output`), so a failure leaves no
  partial file; the renamed file gets the mode a plain ``open()`` would give it (0666 less
  the umask), not the temporary file's 0600.
* ``--out-dir DIR`` names a folder: an existing folder that takes files, or a new one whose
  nearest existing parent is a writable folder (it is created, with its missing parents).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import tempfile
from pathlib import Path

__all__ = ["error_exit", "CliError", "positive_float_arg", "finite_float_arg", "nonneg_float_arg", "int_arg",
           "output_file", "output_dir", "input_file", "figure_file", "atomic_output", "read_config",
           "MAX_REPEATS", "FIGURE_SUFFIXES", "Parser", "deprecated_alias"]

#: upper bound of --repeats of the benchmarks (a typo such as 1e9 would run for days)
MAX_REPEATS = 100_000
#: figure formats matplotlib's Agg backend writes
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


class CliError(ValueError):
    """A bad command-line input; the message names it, its value and what is allowed."""


def error_exit(msg: str) -> int:
    """Print ``rotor-hht: error: msg`` on stderr; the exit status of a bad input, 2."""
    print(f"rotor-hht: error: {msg}", file=sys.stderr)
    return 2


def _number(text: str) -> float:
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a finite number")
    return x


def _range(lo, hi, lo_open=False) -> str:
    low = f"> {lo:g}" if lo_open else f">= {lo:g}"
    if lo is not None and hi is not None:
        return f"{low} and <= {hi:g}"
    return low if lo is not None else f"<= {hi:g}"


def finite_float_arg(lo: float | None = None, hi: float | None = None, unit: str = ""):
    """argparse type: a finite float in [lo, hi] (either bound optional)."""
    def conv(text: str) -> float:
        x = _number(text)
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a finite number {_range(lo, hi)}{unit}")
        return x
    return conv


def positive_float_arg(hi: float | None = None, unit: str = ""):
    """argparse type: a finite float > 0 (and <= hi)."""
    def conv(text: str) -> float:
        x = _number(text)
        if x <= 0 or (hi is not None and x > hi):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed a finite number "
                                             f"{_range(0.0, hi, lo_open=True)}{unit}")
        return x
    return conv


def nonneg_float_arg(hi: float | None = None, unit: str = ""):
    """argparse type: a finite float >= 0 (and <= hi)."""
    return finite_float_arg(0.0, hi, unit)


def int_arg(lo: int | None = None, hi: int | None = None, extra: tuple[int, ...] = ()):
    """argparse type: an integer in [lo, hi], or one of ``extra`` (e.g. -1 meaning 'all')."""
    def conv(text: str) -> int:
        try:
            x = int(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed an integer") from None
        if x in extra:
            return x
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            rng = (f"from {lo} to {hi}" if lo is not None and hi is not None
                   else f">= {lo}" if lo is not None else f"<= {hi}")
            if extra:
                rng += " or " + " or ".join(str(e) for e in extra)
            raise argparse.ArgumentTypeError(f"{text!r} is invalid: allowed an integer {rng}")
        return x
    return conv


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``rotor-hht CMD: error: argument --x: 'v' is invalid: allowed ...``
    (exit 2), pointing at ``--help`` instead of printing the whole usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _writable_dir(d: Path) -> bool:
    return os.access(d, os.W_OK | os.X_OK)


def _takes_files(d: Path) -> str | None:
    """None if a file can be created in folder ``d`` (one is created and removed), else the reason.

    ``os.access`` says yes to root everywhere, also in /proc and on a read-only mount."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".rotor-hht-probe.", dir=d)
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return None


def _umask() -> int:
    """The process's umask (read without changing it where /proc tells it)."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    old = os.umask(0o022)
    os.umask(old)
    return old


def output_file(path, option: str = "--out", suffixes: tuple[str, ...] | None = None) -> Path:
    """Check an output file name before any work: suffix, not a folder, folder exists and is writable."""
    p = Path(path)
    what = f"{option} = {str(path)!r}"
    if p.is_dir():
        raise CliError(f"{what} is an existing folder: allowed a file name"
                       + (f" ending in {' or '.join(suffixes)}" if suffixes else ""))
    if suffixes and p.suffix.lower() not in suffixes:
        raise CliError(f"{what} is invalid: allowed a file name ending in {' or '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise CliError(f"{what}: its folder {str(parent)!r} does not exist (create it first)")
    if not parent.is_dir():
        raise CliError(f"{what}: {str(parent)!r} is a file, not a folder")
    if not _writable_dir(parent):
        raise CliError(f"{what}: the folder {str(parent)!r} is not writable")
    reason = _takes_files(parent)
    if reason is not None:
        raise CliError(f"{what}: cannot write a file in {str(parent)!r} ({reason}): allowed a folder that takes files")
    if p.exists() and not os.access(p, os.W_OK):
        raise CliError(f"{what}: the file exists and is not writable")
    return p


def figure_file(path, option: str = "--figure") -> Path:
    """An output figure: :func:`output_file` with the formats matplotlib writes."""
    return output_file(path, option, FIGURE_SUFFIXES)


def output_dir(path, option: str = "--out-dir") -> Path:
    """Check an output folder: an existing writable folder, or creatable under a writable one."""
    p = Path(path)
    what = f"{option} = {str(path)!r}"
    if p.exists():
        if not p.is_dir():
            raise CliError(f"{what} is an existing file: allowed a folder")
        if not _writable_dir(p):
            raise CliError(f"{what}: the folder is not writable")
        reason = _takes_files(p)
        if reason is not None:
            raise CliError(f"{what}: cannot write a file there ({reason}): allowed a folder that takes files")
        return p
    anc = p.absolute().parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise CliError(f"{what}: {str(anc)!r} is a file, not a folder")
    if not _writable_dir(anc):
        raise CliError(f"{what}: cannot create it, {str(anc)!r} is not writable")
    reason = _takes_files(anc)
    if reason is not None:
        raise CliError(f"{what}: cannot create it in {str(anc)!r} ({reason}): allowed a folder that takes files")
    return p


def input_file(path, option: str = "FILE", allow_dir: bool = False) -> Path:
    """Check an input file: it exists, is a file (or a folder when allowed) and is readable."""
    p = Path(path)
    what = f"{option} = {str(path)!r}"
    if not p.exists():
        raise CliError(f"{what}: no such file")
    if p.is_dir() and not allow_dir:
        raise CliError(f"{what} is a folder: allowed a file")
    if not os.access(p, os.R_OK):
        raise CliError(f"{what}: not readable")
    return p


def read_config(path, option: str = "--config"):
    """Load a configuration file (YAML, as 'rotor-hht config' prints) after checking the file itself.

    Refused: a missing file, a folder, a binary or non-UTF-8 file, and an empty file (which
    would silently run the defaults)."""
    from rotor_sim_node.model.config import load_yaml
    p = input_file(path, option)
    raw = p.read_bytes()
    what = f"{option} = {str(path)!r}"
    if b"\x00" in raw:
        raise CliError(f"{what} is a binary file: allowed a YAML text file (as 'rotor-hht config' prints)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CliError(f"{what} is not UTF-8 text (byte {exc.start}): allowed a YAML text file") from None
    if not text.strip() or all(not ln.strip() or ln.lstrip().startswith("#") for ln in text.splitlines()):
        raise CliError(f"{what} is empty: allowed a YAML mapping of configuration fields "
                       "(print the complete one with 'rotor-hht config')")
    return load_yaml(p)


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path``; rename it to ``path`` on success, delete it on failure.

    The temporary name keeps the suffix (numpy and matplotlib choose the format from it). The
    temporary file is created 0600 (``mkstemp``); before the rename it gets the mode of a file
    created with ``open()``, 0666 less the umask."""
    p = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=f".part{p.suffix}",
                                   dir=p.parent if str(p.parent) else ".")
    except OSError as exc:
        raise CliError(f"{str(path)!r}: cannot write a file there ({exc.strerror})") from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class _DeprecatedAlias(argparse.Action):
    def __init__(self, option_strings, dest, new: str = "", **kw):
        self.new = new
        super().__init__(option_strings, dest, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        import sys
        print(f"{parser.prog}: warning: {option_string} is deprecated, use {self.new}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def deprecated_alias(parser, old: str, new: str, dest: str, **kw) -> None:
    """Accept ``old`` as a hidden, deprecated spelling of option ``new`` (same ``dest``), with a warning."""
    parser.add_argument(old, dest=dest, action=_DeprecatedAlias, new=new, default=argparse.SUPPRESS,
                        help=argparse.SUPPRESS, **kw)
