"""``arianna serve VENUE...``: the live venue server (phones stream camera + IMU, guidance comes back).

HTTPS by default (phone browsers give camera and motion sensors only to secure pages): ``--cert F
--key F`` for a certificate of your own, ``--self-signed`` to make one for this machine's LAN
names and keep it (``runtime.serve.tls``). ``--insecure-http`` is for tests on loopback only.
On start the page URL of each venue is printed with a QR code for the entrance (``--qr-png FILE``
writes it as an image too). ``--record DIR`` writes every walk as a recording (format v1) that
``arianna navigate`` replays to the same events: the survey step of an installation. Ctrl-C
stops: open walks are ended and their recordings finished.
"""

from __future__ import annotations

import argparse
import asyncio
import ipaddress
import io
import logging
import os
import signal
import urllib.parse
import sys
import time
from pathlib import Path

from runtime.errors import UsageError

__all__ = ["add_arguments", "run"]

HTTPS_PORT, HTTP_PORT = 8443, 8080
SHUTDOWN_S = 5.0  # [s] open connections get this long to close on Ctrl-C / SIGTERM (aiohttp's default is 60)
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
              "VECLIB_MAXIMUM_THREADS", "OPENCV_FOR_THREADS_NUM")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``arianna serve``."""
    parser.add_argument("venues", nargs="+", metavar="VENUE", help="venue folders, venue.yaml files or bundled venue ids")
    parser.add_argument("--host", help="address to listen on (default: every address; 127.0.0.1 with --insecure-http)")
    parser.add_argument("--port", type=int, help=f"port (default {HTTPS_PORT}; {HTTP_PORT} with --insecure-http)")
    parser.add_argument("--cert", metavar="F", help="TLS certificate (PEM) of this server")
    parser.add_argument("--key", metavar="F", help="private key (PEM) of --cert")
    parser.add_argument("--self-signed", action="store_true",
                        help="make (once) and use a self-signed certificate for this machine's LAN names")
    parser.add_argument("--insecure-http", action="store_true",
                        help="plain HTTP, for tests on loopback only (phones give no camera or sensors to it)")
    parser.add_argument("--camera", metavar="FILE",
                        help="the phones' camera: an OpenCV calibration file (arianna calibrate-camera) or a calibrated "
                             "phone model's name, used for visitors whose hello gives no intrinsics (default: each phone "
                             "model's own calibration if kept, else the hello's field of view)")
    parser.add_argument("--record", metavar="DIR", help="write every walk as a recording into DIR (off by default)")
    parser.add_argument("--max-sessions", type=int, default=25, metavar="N", help="visitors at once (default 25)")
    parser.add_argument("--qr-png", metavar="FILE", help="also write the entrance QR code of the first venue as PNG")
    parser.add_argument("--qr-from", metavar="PLACE",
                        help="the place where the entrance QR code is posted (a node, POI or landmark id of the first "
                             "venue): the page opened from it starts there instead of waiting for a floor marker")
    parser.add_argument("--processes", type=int, metavar="N",
                        help="navigator processes (default: one per CPU when there are several; 0: threads of the "
                             "server process, which share its GIL)")
    parser.add_argument("--workers", type=int, metavar="N", help="with --processes 0: navigator threads (default: min(4, CPUs))")
    parser.add_argument("--lang", metavar="LANG",
                        help="language visitors hear: en or it (default: each venue's `language`); a phone whose "
                             "language is another of the venue's languages hears that one")
    parser.add_argument("--quiet", action="store_true", help="no QR code in the terminal, no session log lines")


def _check(args: argparse.Namespace) -> None:
    modes = sum((bool(args.cert or args.key), args.self_signed, args.insecure_http))
    if modes == 0:
        raise UsageError("HTTPS needs a certificate", where="arianna serve",
                         hint="give --self-signed (made once for this machine), or --cert F --key F; "
                              "--insecure-http is for loopback tests only")
    if modes > 1:
        raise UsageError("choose one of --cert/--key, --self-signed and --insecure-http", where="arianna serve")
    if bool(args.cert) != bool(args.key):
        raise UsageError("--cert and --key go together", where="arianna serve", hint="give both files")
    if args.insecure_http:
        host = args.host or "127.0.0.1"
        try:
            loopback = ipaddress.ip_address(host).is_loopback
        except ValueError:
            loopback = host == "localhost"
        if not loopback:
            raise UsageError(f"--insecure-http listens on loopback only, not on {host!r}", where="arianna serve",
                             hint="phones need HTTPS: use --self-signed on the LAN")
    if not 1 <= args.max_sessions <= 10000:
        raise UsageError(f"--max-sessions must be 1..10000, not {args.max_sessions}", where="arianna serve")
    if args.port is not None and not 0 <= args.port <= 65535:
        raise UsageError(f"--port must be 0..65535, not {args.port}", where="arianna serve")
    if args.processes is not None and not 0 <= args.processes <= 64:
        raise UsageError(f"--processes must be 0..64, not {args.processes}", where="arianna serve")
    if args.workers is not None and not 1 <= args.workers <= 64:
        raise UsageError(f"--workers must be 1..64, not {args.workers}", where="arianna serve")


def _record_dir(raw: str | None) -> Path | None:
    if raw is None:
        return None
    path = Path(raw)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the recording folder: {exc.strerror or exc}", where=raw,
                         hint="choose a writable --record DIR") from exc
    if not os.access(path, os.W_OK | os.X_OK):
        raise UsageError("the recording folder is not writable", where=raw, hint="choose a writable --record DIR")
    return path


def _ssl(args: argparse.Namespace):
    from runtime.serve import tls

    if args.insecure_http:
        return None
    if args.self_signed:
        cert, key, made = tls.self_signed()
        print(f"arianna: {'made' if made else 'using'} the self-signed certificate {cert}", file=sys.stderr)
        return tls.ssl_context(cert, key)
    return tls.ssl_context(Path(args.cert), Path(args.key))


def _urls(args: argparse.Namespace, port: int, venue_ids: list[str]) -> list[str]:
    from runtime.serve.tls import lan_addresses

    scheme = "http" if args.insecure_http else "https"
    host = args.host
    if host in (None, "0.0.0.0", "::"):
        lan = [] if args.insecure_http else lan_addresses()
        host = lan[0] if lan else "127.0.0.1"
    shown = f"[{host}]" if ":" in host else host
    return [f"{scheme}://{shown}:{port}/v/{vid}" for vid in venue_ids]


def _qr(url: str, png: str | None, quiet: bool) -> None:
    import segno

    from runtime.fsio import atomic_write_bytes

    code = segno.make(url, error="m")
    if not quiet:
        buf = io.StringIO()
        code.terminal(out=buf, compact=True)
        print(buf.getvalue(), end="")
    if png:
        out = io.BytesIO()
        code.save(out, kind="png", scale=10, border=4)
        try:
            atomic_write_bytes(png, out.getvalue())
        except OSError as exc:
            raise UsageError(f"cannot write the QR code: {exc.strerror or exc}", where=png) from exc
        print(f"arianna: wrote the entrance QR code of {url} to {png}", file=sys.stderr)


async def _serve(args: argparse.Namespace, t_start: float) -> int:
    from aiohttp import web

    from runtime.serve.app import Server
    from runtime.serve.venues import load_served

    import cv2

    cv2.setNumThreads(1)  # many sessions on few cores: the worker threads are the parallelism, not OpenCV's pool
    from runtime.guidance.i18n import check_language

    lang = check_language(args.lang, where="--lang") if args.lang else None
    venues = load_served(args.venues)
    for served in venues.values():
        if lang and lang not in served.venue.spoken_languages:
            print(f"arianna: note: venue {served.id!r} has no {lang!r} texts (its languages: "
                  f"{', '.join(served.venue.spoken_languages)}): its names and descriptions are heard in "
                  f"{served.language!r}", file=sys.stderr)
    first = next(iter(venues.values()))
    if args.qr_from and not first.has_place(args.qr_from):
        raise UsageError(f"--qr-from {args.qr_from!r} is not a place of venue {first.id!r}", where="arianna serve",
                         hint=f"give a node, POI or landmark id of it (see 'arianna info {first.id}')")
    record = _record_dir(args.record)
    ssl_ctx = _ssl(args)
    cores = os.cpu_count() or 1
    processes = args.processes if args.processes is not None else (cores if cores > 1 else 0)
    camera = None
    if args.camera:
        from runtime.camera_file import read_camera_file

        camera = read_camera_file(args.camera)  # a bad file stops the server here, with what and where
    server = Server(venues, max_sessions=args.max_sessions, record_dir=record, workers=args.workers, processes=processes,
                    camera_file=camera, language=lang)
    runner = web.AppRunner(server.app(), access_log=None, handle_signals=False, shutdown_timeout=SHUTDOWN_S)
    await runner.setup()
    host = args.host or ("127.0.0.1" if args.insecure_http else None)
    port = args.port if args.port is not None else (HTTP_PORT if args.insecure_http else HTTPS_PORT)
    site = web.TCPSite(runner, host, port, ssl_context=ssl_ctx)
    try:
        await site.start()
    except OSError as exc:
        await runner.cleanup()
        raise UsageError(f"cannot listen on {host or '*'}:{port}: {exc.strerror or exc}", where="arianna serve",
                         hint="choose another --port, or stop what uses it") from exc
    port = site._server.sockets[0].getsockname()[1]
    urls = _urls(args, port, list(venues))
    if args.qr_from:
        urls[0] += "?" + urllib.parse.urlencode({"from": args.qr_from})
    if args.insecure_http:
        print("arianna: plain HTTP on loopback, for tests only: phones give the camera and sensors to HTTPS pages only",
              file=sys.stderr)
    for url in urls:
        print(url, flush=True)
    _qr(urls[0], args.qr_png, args.quiet)
    print(f"arianna: serving {', '.join(venues)} (max {args.max_sessions} visitors, navigators in "
          f"{str(processes) + ' processes' if processes else 'threads'}"
          f"{', recording to ' + str(record) if record else ''}); ready in {time.monotonic() - t_start:.1f} s; "
          "Ctrl-C stops", file=sys.stderr, flush=True)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    await stop.wait()
    print("arianna: stopping: ending the open walks", file=sys.stderr, flush=True)
    await runner.cleanup()
    for path in server.recordings:
        print(f"arianna: recorded {path}", file=sys.stderr)
    return 0


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C / SIGTERM; returns the exit code."""
    t_start = time.monotonic()
    _check(args)
    for var in THREAD_ENV:  # before numpy and OpenCV load: one thread each, the sessions are the parallelism
        os.environ.setdefault(var, "1")  # (a BLAS pool per 5x5 product spins CPU that no session gets)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, format="arianna: %(message)s",
                        stream=sys.stderr)
    logging.getLogger("aiohttp").setLevel(logging.WARNING)
    return asyncio.run(_serve(args, t_start))
