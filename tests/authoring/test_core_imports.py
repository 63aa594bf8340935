"""The runtime (and its CLI and venue modules) never imports Textual or the authoring package."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import sys
import runtime, runtime.cli, runtime.errors, runtime.fsio
import runtime.venue.model, runtime.venue.loader, runtime.venue.validate, runtime.venue.writer, runtime.venue.graph
runtime.cli.build_parser("validate")
bad = sorted(m for m in sys.modules if m == "textual" or m.startswith(("textual.", "authoring")))
print(",".join(bad))
"""


def test_runtime_imports_without_textual():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"runtime imported {out.stdout.strip()}"


def test_authoring_model_and_commands_import_without_textual():
    code = "import sys, authoring.model.session, authoring.geojson_import, authoring.markers, runtime.cli\n"
    code += "runtime.cli.build_parser('markers'); runtime.cli.build_parser('export')\n"
    code += "print(any(m == 'textual' or m.startswith('textual.') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
