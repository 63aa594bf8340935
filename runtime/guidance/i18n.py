"""The runtime's own sentences in the walker's language: gettext catalogues, made with Babel.

English is the source language: the messages in :mod:`phrases`, :mod:`wording` and the engine are
English ``msgid`` strings marked for translation (``t.gettext("...")``, ``t.ngettext(...)`` for
plurals, ``t.pgettext(context, ...)`` where one English word has two translations). Each other
language has ``locale/<lang>/LC_MESSAGES/arianna.po`` (the translator's file, with its plural rule)
and ``arianna.mo`` (compiled from it), which the runtime reads with the standard library's
:mod:`gettext`: nothing beyond Python is needed to speak Italian. Babel extracts the messages into
``locale/arianna.pot``, updates the ``.po`` files and compiles them
(``python -m runtime.guidance.catalogs update|compile|check``, see :mod:`runtime.guidance.catalogs`).

Placeholders are ``str.format`` names (``{distance}``, ``{name}``), so a translation may reorder
them. A language is named by its ISO 639-1 code; region variants ("it-IT", "en_GB") fall back to
the base language's catalogue.

Example::

    >>> tr("it").ngettext("{n} metre", "{n} metres", 6).format(n=6)
    '6 metri'
    >>> tr("it").ngettext("{n} metre", "{n} metres", 1).format(n=1)
    'un metro'
"""

from __future__ import annotations

import gettext
import re
from functools import lru_cache
from pathlib import Path

from runtime.errors import UsageError

__all__ = ["DEFAULT_LANGUAGE", "DOMAIN", "LANGUAGES", "LOCALE_DIR", "N_", "base_language", "check_language",
           "spoken_language", "supported", "tr", "voice"]

DOMAIN = "arianna"
LOCALE_DIR = Path(__file__).with_name("locale")
DEFAULT_LANGUAGE = "en"
#: languages the runtime speaks completely (English is the source; the others have a catalogue)
LANGUAGES = ("en", "it")
#: the espeak-ng voice of each language
VOICES = {"en": "en", "it": "it"}
LANGUAGE_NAMES = {"en": "English", "it": "Italian"}
_TAG = re.compile(r"^[A-Za-z]{2,3}([-_][A-Za-z0-9]{1,8})*$")


def N_(message: str) -> str:  # noqa: N802 - the gettext convention Babel extracts
    """Mark ``message`` for extraction without translating it now (constants translated when spoken)."""
    return message


def base_language(tag: str) -> str:
    """The base language of a BCP 47 / POSIX tag: "it-IT" -> "it", "en_GB" -> "en", "" -> ""."""
    return re.split(r"[-_]", str(tag).strip(), maxsplit=1)[0].lower()


def supported(tag: str) -> bool:
    """True when the runtime has the sentences of ``tag``'s base language."""
    return base_language(tag) in LANGUAGES


def check_language(tag: str, where: str | None = None) -> str:
    """The base language of ``tag`` when the runtime speaks it.

    Raises:
        UsageError: not a language tag, or a language without a catalogue (the message lists them).
    """
    listing = ", ".join(f"{code} ({LANGUAGE_NAMES[code]})" for code in LANGUAGES)
    if not isinstance(tag, str) or not _TAG.match(tag.strip()):
        raise UsageError(f"{tag!r} is not a language code", where=where, hint=f"give one of: {listing}")
    lang = base_language(tag)
    if lang not in LANGUAGES:
        raise UsageError(f"the navigator does not speak {tag!r} yet", where=where,
                         hint=f"languages: {listing} (a translator adds one as runtime/guidance/locale/<code>/"
                              "LC_MESSAGES/arianna.po, see runtime/guidance/catalogs.py)")
    return lang


@lru_cache(maxsize=None)
def _translations(lang: str) -> gettext.NullTranslations:
    if lang == DEFAULT_LANGUAGE:
        return gettext.NullTranslations()
    try:
        return gettext.translation(DOMAIN, LOCALE_DIR, [lang])
    except OSError as exc:  # the compiled catalogue did not travel with the package
        raise UsageError(f"the {lang!r} catalogue is missing ({exc})", where=str(LOCALE_DIR),
                         hint="reinstall arianna, or compile it: python -m runtime.guidance.catalogs compile") from None


def tr(lang: str | None = None) -> gettext.NullTranslations:
    """The translations of ``lang`` (None or "": English); ``gettext``, ``ngettext``, ``pgettext``.

    A language the runtime does not speak gives English (callers that take a language from a
    user check it first with :func:`check_language`).
    """
    base = base_language(lang or DEFAULT_LANGUAGE)
    return _translations(base if base in LANGUAGES else DEFAULT_LANGUAGE)


def voice(lang: str | None) -> str:
    """The espeak-ng voice that speaks ``lang`` ("en" for a language without one)."""
    return VOICES.get(base_language(lang or DEFAULT_LANGUAGE), VOICES[DEFAULT_LANGUAGE])


def spoken_language(venue, requested: str | None = None, warn=None) -> str:
    """The language a walk in ``venue`` is spoken in: ``requested`` (``--lang``), else the venue's.

    ``warn`` (e.g. a print to stderr) is told when the venue has no texts of its own in the
    language asked for (then its names and descriptions are heard in its default language).

    Raises:
        UsageError: ``requested`` is not a language the navigator speaks.
    """
    if not requested:
        return venue.language
    lang = check_language(requested, where="--lang")
    if warn is not None and lang not in venue.spoken_languages:
        warn(f"venue {venue.id!r} has no {LANGUAGE_NAMES[lang]} texts (its languages: "
             f"{', '.join(venue.spoken_languages)}): its names and descriptions are spoken in {venue.language!r}")
    return lang
