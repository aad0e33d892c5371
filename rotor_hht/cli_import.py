"""``rotor-hht import``: a CSV or WAV recording of a plant to the project's MCAP.

    rotor-hht import run.csv --out run.mcap --lateral-y x_um --lateral-z y_um --keyphasor kp \\
        --lateral-unit um --sample-rate 10240
    rotor-hht import run.wav --out run.mcap --lateral-y 0 --lateral-z 1 --torsional 2 --angle 3 \\
        --angle-unit rad --lateral-unit mil --lateral-scale 20 --torsional-unit deg --torsional-scale 0.5

``--probe-angles A1,A2`` (deg from vertical up, clockwise seen from the drive end; one angle
with one probe) and ``--rotation cw|ccw`` (seen from the drive end) record the probe geometry
in the MCAP (metadata record ``rotor_hht.probes``, :mod:`msgs_util.probes`); the analysis turns
the two probes into the rotor frame with it. Without them nothing is recorded and the analysis
assumes the simulator's frame (0 and 90 deg, cw) and says so.

The result holds ``/rotor/vibration`` chunks in the wire format, so ``rotor-hht analyze
run.mcap`` (and ``rotor-hht play`` to the live monitor node) take it as a simulator
recording. The conversion is :mod:`msgs_util.importers`.
"""
from __future__ import annotations

import json
import sys

__all__ = ["register"]


def register(subparsers) -> None:
    from msgs_util.importers import ANGLE_UNITS, LATERAL_UNITS, TORSIONAL_UNITS
    p = subparsers.add_parser("import", help="a CSV or WAV recording to the project's MCAP (/rotor/vibration)",
                              description="Convert a plant recording (CSV with a header row, or WAV with one "
                                          "channel per signal) to an MCAP of /rotor/vibration chunks: column "
                                          "mapping, units, sample rate, and the shaft angle from an angle column "
                                          "or a once-per-revolution keyphasor pulse.")
    p.add_argument("file", metavar="FILE", help="recording: .csv or .wav")
    p.add_argument("--out", required=True, metavar="FILE.mcap", help="the MCAP to write")
    g = p.add_argument_group("columns (CSV: header names; WAV: channel numbers from 0)")
    g.add_argument("--lateral-y", required=True, metavar="COL", help="lateral displacement probe (vertical if two)")
    g.add_argument("--lateral-z", metavar="COL", help="a second lateral probe (horizontal)")
    g.add_argument("--torsional", metavar="COL", help="torsional vibration, where measured")
    a = g.add_mutually_exclusive_group(required=True)
    a.add_argument("--angle", metavar="COL", help="shaft angle (wrapped or not)")
    a.add_argument("--keyphasor", metavar="COL", help="once-per-revolution keyphasor pulse (the angle is derived)")
    g.add_argument("--time", metavar="COL", help="CSV: time column in seconds (gives the sample rate)")
    u = p.add_argument_group("units and rate")
    u.add_argument("--lateral-unit", default="m", choices=tuple(LATERAL_UNITS), help="default m")
    u.add_argument("--torsional-unit", default="rad", choices=tuple(TORSIONAL_UNITS), help="default rad")
    u.add_argument("--angle-unit", default="deg", choices=tuple(ANGLE_UNITS), help="default deg")
    u.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                   help="sample rate (CSV without --time: required; WAV: must equal the header's)")
    u.add_argument("--lateral-scale", type=float, default=1.0, metavar="F",
                   help="WAV: lateral full scale in --lateral-unit (default 1)")
    u.add_argument("--torsional-scale", type=float, default=1.0, metavar="F",
                   help="WAV: torsional full scale in --torsional-unit (default 1)")
    add_probe_options(p)
    p.add_argument("--chunk", type=int, default=90, metavar="N", help="samples per message (default 90)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_import)


def add_probe_options(p) -> None:
    """``--probe-angles`` and ``--rotation`` (import and analyze)."""
    g = p.add_argument_group("probe geometry (viewed from the drive end; docs/recordings.md)")
    g.add_argument("--probe-angles", default=None, metavar="A1[,A2]",
                   help="mounting angle of each lateral probe in deg from vertical up, positive clockwise as seen "
                        "from the drive end (lateral_y's, lateral_z's), e.g. 45,-45 (write --probe-angles=-45,45 "
                        "when the first is negative); default: the simulator's 0,90")
    g.add_argument("--rotation", default=None, metavar="cw|ccw",
                   help="sense of rotation as seen from the drive end (default: the simulator's cw)")


def probe_options(args, n_probes: int | None = None):
    """``(angles or None, rotation or None)`` of ``--probe-angles`` / ``--rotation``, validated (ValueError
    naming the option); ``n_probes``: the number of lateral probes the angles must match."""
    from msgs_util.probes import check_rotation, parse_angles
    angles = None if args.probe_angles is None else parse_angles(args.probe_angles, "--probe-angles")
    rotation = None if args.rotation is None else check_rotation(args.rotation, "--rotation")
    if angles is not None and n_probes is not None and len(angles) != n_probes:
        from msgs_util.errors import fail
        fail("--probe-angles", args.probe_angles, f"{n_probes} angle(s), one per lateral probe ("
             + ("--lateral-y only: A1" if n_probes == 1 else "--lateral-y and --lateral-z: A1,A2") + ")")
    return angles, rotation


_MAGIC = {b"\x89PNG": "a PNG image", b"\xff\xd8\xff": "a JPEG image", b"%PDF": "a PDF document",
          b"PK\x03\x04": "a zip archive (e.g. .npz)", b"\x89HDF": "an HDF5 file", b"RIFF": "a RIFF/WAV file"}


def _check_csv_text(path: str) -> None:
    """A CSV must be UTF-8 text: say so, naming the file (and what it looks like), instead of a codec error."""
    from rotor_hht.cli_checks import CliError
    with open(path, "rb") as fh:
        raw = fh.read()
    what = f"FILE = {path!r}"
    kind = next((name for magic, name in _MAGIC.items() if raw.startswith(magic)), None)
    try:
        raw.decode("utf-8")
        bad = None
    except UnicodeDecodeError as exc:
        bad = exc.start
    if kind is not None or bad is not None or b"\x00" in raw:
        looks = f", it looks like {kind}" if kind else ""
        where = f" (byte {bad} is 0x{raw[bad]:02x}{looks})" if bad is not None else f" ({kind or 'binary'})"
        raise CliError(f"{what} is not a UTF-8 text file{where}: allowed a CSV text file with a header row "
                       "(or a .wav recording)")


def _cmd_import(args) -> int:
    from msgs_util.importers import ImportSpec, read_recording, write_mcap
    from rotor_hht.cli_checks import input_file, output_file
    input_file(args.file, "FILE")
    output_file(args.out, "--out", (".mcap",))
    if args.file.lower().endswith(".csv"):
        _check_csv_text(args.file)
    from msgs_util.probes import DEFAULT_ANGLES_DEG, DEFAULT_ROTATION, ProbeGeometry
    n_probes = 1 if args.lateral_z is None else 2
    angles, rotation = probe_options(args, n_probes)
    probes = None if angles is None and rotation is None else ProbeGeometry(
        angles or DEFAULT_ANGLES_DEG[:n_probes], rotation or DEFAULT_ROTATION)
    try:
        spec = ImportSpec(lateral_y=args.lateral_y, lateral_z=args.lateral_z, torsional=args.torsional,
                          shaft_angle=args.angle, keyphasor=args.keyphasor, time=args.time,
                          lateral_unit=args.lateral_unit, torsional_unit=args.torsional_unit,
                          angle_unit=args.angle_unit, sample_rate_hz=args.sample_rate,
                          lateral_scale=args.lateral_scale, torsional_scale=args.torsional_scale, probes=probes)
        rec = read_recording(args.file, spec)
        info = write_mcap(rec, args.out, chunk_samples=args.chunk)
    except UnicodeDecodeError as exc:
        print(f"rotor-hht: error: FILE = {args.file!r} is not UTF-8 text (byte {exc.start}): allowed a CSV text "
              "file with a header row", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"rotor-hht: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(info, indent=1))
    else:
        print(f"wrote {info['path']}: {info['samples']} samples ({info['duration_s']:.3f} s at {info['fs']:g} Hz, "
              f"shaft {info['speed_hz']:.4g} Hz), channels {', '.join(info['channels'])}, {info['messages']} "
              f"messages" + (f"; {info['dropped_samples']} samples outside the keyphasor pulses dropped"
                             if info["dropped_samples"] else "")
              + (f"; probe geometry {probes.text()}" if probes is not None else
                 "; no probe geometry given (analysis assumes the simulator's 0,90 deg, cw)"))
    return 0
