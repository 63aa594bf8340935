"""The ``arianna`` command line: one dispatcher, one module per command, imported lazily.

Each command module exposes ``add_arguments(parser)`` and ``run(args) -> int``. Authoring commands
live in :mod:`authoring.commands` and are imported only when called, so ``import runtime`` never
loads Textual. Exit codes: 0 ok, 1 the work ran and found problems, 2 bad usage or unreadable input.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from runtime import __version__
from runtime.errors import AriannaError, file_access_error
from runtime.terminal import escape_controls, install

__all__ = ["COMMANDS", "main", "build_parser"]

#: command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("runtime.commands.demo", "simulate a walk in the bundled demo venue and navigate it end to end"),
    "validate": ("runtime.commands.validate", "every problem of a venue, with file, line, element id and message"),
    "info": ("runtime.commands.info", "counts, tape length, bounding box and destinations of a venue"),
    "route": ("runtime.commands.route", "the route between two places and the instructions that would be spoken"),
    "simulate": ("runtime.commands.simulate", "write a synthetic recording (camera + IMU + truth) of a walk"),
    "import": ("runtime.commands.import_cmd", "turn a real phone export into a recording"),
    "navigate": ("runtime.commands.navigate", "run the runtime on a recording and print guidance events"),
    "vision": ("runtime.commands.vision", "run the vision stage on an image, a video or a recording"),
    "steps": ("runtime.commands.steps", "run step detection on an IMU file or recording"),
    "calibrate": ("runtime.commands.calibrate", "fit the venue's tape colour models from photos or a recording of its tape"),
    "calibrate-camera": ("runtime.commands.calibrate_camera", "a phone camera's intrinsics from photos of the ChArUco sheet"),
    "calibrate-steps": ("runtime.commands.calibrate_steps", "fit the walker's step length (Weinberg beta) on a walk of known length"),
    "eval": ("runtime.commands.eval_cmd", "the paper's experiments: PDR-only against the fused tracker"),
    "bench": ("runtime.commands.bench", "per-stage cost and real-time factor"),
    "serve": ("runtime.commands.serve", "the live venue server: phones stream camera and IMU, guidance comes back"),
    "author": ("authoring.commands.author", "the authoring TUI (creates the venue if it does not exist)"),
    "markers": ("authoring.commands.markers", "printable marker sheets (PNG or PDF) at true size"),
    "export": ("authoring.commands.export", "export a venue as GeoJSON or as an IMDF archive"),
    "import-geojson": ("authoring.commands.import_geojson", "start a venue from a GeoJSON file"),
}


#: commands that draw the whole terminal themselves (their output is not escaped text)
_FULL_SCREEN = frozenset({"author"})


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse exits 2 on bad usage, as the design wants
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser; with ``command``, only that sub-command's module is imported."""
    parser = _Parser(prog="arianna", description="ARIANNA venue toolkit and navigation runtime.")
    parser.add_argument("--version", action="version", version=f"arianna {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    Everything a command prints goes through :mod:`runtime.terminal`: control and bidi characters
    in names and texts from outside are escaped (not for the full-screen TUI, which draws itself).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    if command is not None and command not in COMMANDS:
        command = None
    saved = sys.stdout, sys.stderr
    if command not in _FULL_SCREEN:
        sys.stdout, sys.stderr = install(sys.stdout, sys.stderr)
    try:
        return _dispatch(argv, command)
    finally:
        sys.stdout, sys.stderr = saved


def _dispatch(argv: list[str], command: str | None) -> int:
    try:
        parser = build_parser(command)
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        module = importlib.import_module(COMMANDS[args.command][0])
        return int(module.run(args) or 0)
    except AriannaError as exc:
        print(f"arianna: error: {escape_controls(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as exc:  # a file the command reads or writes: disk full, read-only, no permission, bad name
        print(f"arianna: error: {escape_controls(str(file_access_error(exc)))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("arianna: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
