"""Keep the gettext catalogues of the runtime's sentences up to date, with Babel.

    python -m runtime.guidance.catalogs update    # extract -> locale/arianna.pot, merge into each .po
    python -m runtime.guidance.catalogs compile   # each .po -> .mo (what the runtime reads)
    python -m runtime.guidance.catalogs check     # exit 1 when a message is untranslated or a .mo is stale

Babel (a test/maintainer dependency, not a runtime one) extracts every ``gettext`` / ``ngettext``
/ ``pgettext`` / ``N_`` call with a literal message from the modules in :data:`SOURCES`,
with the ``TRANSLATORS:`` comments above them; the translator then edits
``locale/<lang>/LC_MESSAGES/arianna.po`` (a new message arrives empty; a changed one fuzzy) and
compiles. :func:`problems` is what ``check`` and the tests use: a message in the code that a
catalogue lacks or leaves untranslated or fuzzy, placeholders that differ between an English
message and its translation, a ``.mo`` that is not the compilation of its ``.po``.
"""

from __future__ import annotations

import io
import re
import sys
from pathlib import Path

from runtime.fsio import atomic_write_bytes
from runtime.guidance.i18n import DOMAIN, LANGUAGES, LOCALE_DIR

__all__ = ["SOURCES", "compile_catalog", "extract", "po_path", "problems", "update"]

ROOT = Path(__file__).resolve().parents[2]
#: the modules whose sentences are spoken or printed to the walker (paths from the repository root)
SOURCES = ("runtime/guidance/*.py", "runtime/serve/*.py", "runtime/nav/floors.py", "runtime/venue/levels.py",
           "runtime/venue/levelroute.py")
KEYWORDS = {"gettext": None, "ngettext": (1, 2), "pgettext": ((1, "c"), 2), "N_": None}
_FIELD = re.compile(r"\{(\w*)\}")


def po_path(lang: str) -> Path:
    """The translator's file of ``lang``."""
    return LOCALE_DIR / lang / "LC_MESSAGES" / f"{DOMAIN}.po"


def extract():
    """The messages of :data:`SOURCES` as a Babel catalogue (the template)."""
    from babel.messages.catalog import Catalog
    from babel.messages.extract import extract_from_file

    cat = Catalog(project="arianna", domain=DOMAIN, charset="utf-8", fuzzy=False,
                  copyright_holder="the ARIANNA contributors",
                  msgid_bugs_address="the ARIANNA issue tracker")
    for pattern in SOURCES:
        for path in sorted(ROOT.glob(pattern)):
            if path.name == "catalogs.py":
                continue
            rel = path.relative_to(ROOT).as_posix()
            for lineno, message, comments, context in extract_from_file(
                    "python", path, keywords=KEYWORDS, comment_tags=("TRANSLATORS:",), strip_comment_tags=True):
                cat.add(message, locations=[(rel, lineno)], auto_comments=comments, context=context)
    return cat


def _read(path: Path):
    from babel.messages.pofile import read_po

    with path.open("rb") as f:
        return read_po(f, domain=DOMAIN)


def _po_bytes(cat) -> bytes:
    from babel.messages.pofile import write_po

    buf = io.BytesIO()
    write_po(buf, cat, width=100, omit_header=False, sort_output=False, ignore_obsolete=False,
             include_previous=True)
    return buf.getvalue()


def _mo_bytes(cat) -> bytes:
    from babel.messages.mofile import write_mo

    buf = io.BytesIO()
    write_mo(buf, cat, use_fuzzy=False)
    return buf.getvalue()


def update() -> list[Path]:
    """Extract the template and merge it into every language's ``.po``; the files written."""
    template = extract()
    written = [atomic_write_bytes(LOCALE_DIR / f"{DOMAIN}.pot", _po_bytes(template))]
    for lang in LANGUAGES[1:]:
        cat = _read(po_path(lang))
        cat.update(template, update_header_comment=False)
        written.append(atomic_write_bytes(po_path(lang), _po_bytes(cat)))
    return written


def compile_catalog() -> list[Path]:
    """Compile every language's ``.po`` to its ``.mo``; the files written."""
    return [atomic_write_bytes(po_path(lang).with_suffix(".mo"), _mo_bytes(_read(po_path(lang))))
            for lang in LANGUAGES[1:]]


def _fields(text: str) -> set[str]:
    return set(_FIELD.findall(text))


def problems() -> list[str]:
    """What is wrong with the catalogues (empty when every sentence is translated and compiled)."""
    template = extract()
    out: list[str] = []
    for lang in LANGUAGES[1:]:
        path = po_path(lang)
        if not path.is_file():
            out.append(f"{path}: missing")
            continue
        cat = _read(path)
        for msg in template:
            if not msg.id:
                continue
            have = cat.get(msg.id, context=msg.context)
            label = f"{lang}: {msg.id!r}" + (f" (context {msg.context!r})" if msg.context else "")
            if have is None:
                out.append(f"{label} is not in {path.name} (run update)")
                continue
            strings = list(have.string) if isinstance(have.string, (list, tuple)) else [have.string]
            if have.fuzzy or not all(s.strip() for s in strings):
                out.append(f"{label} is {'fuzzy' if have.fuzzy else 'untranslated'}")
                continue
            ids = list(msg.id) if isinstance(msg.id, (list, tuple)) else [msg.id]
            want = _fields(ids[-1])
            need = want - {"n"} if len(ids) > 1 else want  # a singular may say "un metro" for {n}
            for s in strings:
                if not need <= _fields(s) <= want:
                    out.append(f"{label}: the translation {s!r} has placeholders {sorted(_fields(s))}, "
                               f"the message {sorted(want)}")
            if not ids[0].startswith(" ") == strings[0].startswith(" "):
                out.append(f"{label}: the translation {strings[0]!r} must keep the leading space")
        mo = path.with_suffix(".mo")
        if not mo.is_file() or mo.read_bytes() != _mo_bytes(cat):
            out.append(f"{mo}: not the compilation of {path.name} (run compile)")
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    what = args[0] if args else "check"
    if what == "update":
        for p in update():
            print(f"wrote {p}")
        return 0
    if what == "compile":
        for p in compile_catalog():
            print(f"wrote {p}")
        return 0
    if what == "check":
        found = problems()
        for line in found:
            print(line)
        print(f"{len(found)} problem(s) in the catalogues")
        return 1 if found else 0
    print("usage: python -m runtime.guidance.catalogs update|compile|check", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
