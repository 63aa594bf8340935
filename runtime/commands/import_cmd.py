"""``arianna import FORMAT SRC --out REC``: turn a phone export or a data set CSV into a recording.

Formats: ``sensorlogger`` (folder or zip), ``phyphox`` (folder or zip of CSVs), ``csv`` (any CSV
with ``--columns``), ``indoor-location`` (a Microsoft Indoor Location Competition path file) and
``getsensordata`` (a GetSensorData / IPIN competition logfile); the last two bring their position
truth into ``truth.csv`` (:mod:`runtime.recording.importers.logfile`). Prints what was imported: samples, duration, rate, frames, missing sensors,
and every dropped row group with its reason and first line. Refuses to replace an existing REC
unless ``--force``; the recording appears atomically, so killing the import leaves nothing half
written. Exit codes: 0 imported (dropped rows are reported, not failures), 2 unreadable input or
bad usage.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from runtime.errors import UsageError
from runtime.recording import rows as R
from runtime.recording.meta import IMU_RATE_RANGE_HZ

FORMATS = ("sensorlogger", "phyphox", "csv", "indoor-location", "getsensordata")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna import``."""
    parser.add_argument("format", choices=FORMATS, help="what SRC is")
    parser.add_argument("src", type=Path, help="the export: a folder, a zip or a CSV file")
    parser.add_argument("--out", type=Path, required=True, help="recording folder to write")
    parser.add_argument("--columns", help="csv: column map, e.g. t_ns,ax,ay,az,_,_,_ (default: the header's names)")
    parser.add_argument("--no-header", action="store_true", help="csv: the file starts with data")
    parser.add_argument("--rate", type=float, help="IMU rate [Hz]; required for a csv without a time column")
    parser.add_argument("--keep", help="csv: comma-separated columns of the map to store in extra.csv")
    parser.add_argument("--delimiter", default=",", help="csv: field separator (default ',')")
    parser.add_argument("--device", default="", help="phone model to note in meta.yaml")
    parser.add_argument("--frame-width", type=int, default=0,
                        help="sensorlogger: downscale video frames to this width [px] (default: keep)")
    parser.add_argument("--force", action="store_true", help="replace an existing recording at --out")
    parser.add_argument("--max-mb", type=float, default=R.MAX_INPUT_BYTES / 1e6,
                        help="refuse input files larger than this [MB] (default 2147)")
    parser.add_argument("--json", action="store_true", help="one JSON object per line, the last a summary")


def _split(text: str | None) -> list[str]:
    return [c.strip() for c in text.split(",")] if text else []


def _run_import(args: argparse.Namespace):
    max_bytes = int(args.max_mb * 1e6)
    if args.format == "csv":
        from runtime.recording.importers.csv_import import import_csv

        delimiter = "\t" if args.delimiter in ("\\t", "tab") else args.delimiter
        return import_csv(args.src, args.out, _split(args.columns) or None, header=not args.no_header,
                          rate_hz=args.rate, delimiter=delimiter, keep=_split(args.keep), overwrite=args.force,
                          device=args.device, max_bytes=max_bytes)
    if args.columns or args.keep or args.no_header:
        raise UsageError("--columns, --keep and --no-header are for the csv format only")
    if args.format in ("indoor-location", "getsensordata"):
        from runtime.recording.importers.logfile import import_logfile

        return import_logfile(args.format, args.src, args.out, overwrite=args.force, device=args.device,
                              max_bytes=max_bytes)
    if args.format == "sensorlogger":
        from runtime.recording.importers.sensorlogger import import_sensorlogger

        return import_sensorlogger(args.src, args.out, overwrite=args.force, device=args.device,
                                   frame_width=args.frame_width or None, max_bytes=max_bytes)
    from runtime.recording.importers.phyphox import import_phyphox

    return import_phyphox(args.src, args.out, overwrite=args.force, device=args.device, max_bytes=max_bytes)


def run(args: argparse.Namespace) -> int:
    """Import and print the summary."""
    low, high = IMU_RATE_RANGE_HZ
    if args.rate is not None and not low <= args.rate <= high:
        raise UsageError(f"--rate is {args.rate:g} Hz, outside the range of a phone's IMU ({low:g}..{high:g} Hz)",
                         hint="give the IMU rate in Hz, e.g. --rate 100")
    if args.format == "csv" and (len(args.delimiter) != 1 and args.delimiter not in ("\\t", "tab")
                                 or args.delimiter in ('"', "'", "\n", "\r", ".", "-", "+")):
        raise UsageError(f"--delimiter must be one character that separates fields, got {args.delimiter!r}",
                         hint="e.g. --delimiter ';' or --delimiter tab")
    if args.max_mb is not None and not args.max_mb > 0:
        raise UsageError(f"--max-mb must be positive, got {args.max_mb:g}")
    report = _run_import(args)
    if args.json:
        for problem in report.problems:
            print(json.dumps({"problem": problem}))
        print(json.dumps({"summary": True, **report.to_dict()}))
        return 0
    print(f"imported {report.format} {report.source} -> {report.out}")
    print(f"  {report.n_imu} IMU samples, {report.duration_s:.2f} s, {report.rate_hz:.1f} Hz, {report.n_frames} frames")
    if report.missing:
        print(f"  not in the source (written as 0): {', '.join(report.missing)}")
    if report.kept:
        print(f"  kept in extra.csv: {', '.join(report.kept)}")
    for problem in report.problems:
        print(f"  {problem}")
    if not report.problems:
        print("  no rows dropped")
    return 0
