"""The visitor page's own words (runtime/serve/web), in the visitor's language, from the gettext catalogues.

The page's labels, buttons, status lines and the sentences it speaks by itself ("Guidance paused.
Tap Resume guidance to go on.", the camera and motion permission sentences, "Connection lost,
stand still.") are the English messages of :data:`PAGE_MESSAGES`, each under a key. They are in
the same catalogues as the navigator's sentences (``python -m runtime.guidance.catalogs update``
extracts them; the translator translates them with the rest), so there is one source of truth
and no hand-kept dictionary in the page's JavaScript:

- ``index.html`` names a message by key in its elements (``<h1 data-msg="start.title"></h1>``,
  left empty there); the server renders the page
  (:func:`render_page`) with every such element filled in the page's language, ``<html lang>``
  set to it, and the whole table as JSON in ``<script id="page-messages">`` for the page's
  scripts (``js/i18n.js``: ``t("walk.paused")``);
- ``GET /api/messages/<lang>`` gives the table of another language (:func:`page_messages`): the
  page switches to the session's language when the welcome names one it was not shown in.

Placeholders are ``str.format`` names (``{name}``), which the page's ``t(key, fields)`` fills.

Example::

    >>> page_messages("it")["walk.pause"]
    'Metti in pausa la guida'
"""

from __future__ import annotations

import html
import json
import re
from functools import lru_cache

from runtime.guidance.i18n import N_, base_language, supported, tr

__all__ = ["PAGE_MESSAGES", "page_language", "page_messages", "render_page"]

#: key -> English message (the msgid). TRANSLATORS: the visitor page of `arianna serve`; a blind
#: visitor hears most of these through the screen reader or the page's own voice.
PAGE_MESSAGES: dict[str, str] = {
    "page.title": N_("ARIANNA guide"),
    "page.title_venue": N_("ARIANNA guide: {venue}"),
    # start screen
    "start.title": N_("Guide me along the tape"),
    "start.intro": N_("This page guides you along the coloured tapes on the floor. Hold the phone in front of you, "
                      "screen up, with the camera pointed at the floor. The phone vibrates while the camera sees "
                      "the tape, and a voice tells you where to turn."),
    "start.place": N_("You are at: {place}."),
    "start.permissions": N_("When you tap Start, the phone asks to use the camera and the motion sensors. The camera "
                            "pictures are used only to see the tape."),
    "start.voice": N_("This page speaks the guidance. Turn this off if you want only your screen reader to read it."),
    "start.button": N_("Start"),
    "start.asking": N_("To guide you, this page needs the camera, pointed at the floor, and the motion sensors. "
                       "Your phone will now ask for permission."),
    "start.cannot": N_("Cannot start: {why}."),
    "start.no_venue": N_("This page cannot guide you: {why}."),
    "start.venue_missing": N_("the venue \"{venue}\" is not served here (HTTP {status})"),
    # why the sensors cannot be used ({why} above and below)
    "why.motion": N_("motion sensors were not allowed. Allow Motion and Orientation access for this site in the "
                     "browser settings, then tap Start again"),
    "why.motion_retry": N_("motion sensors were not allowed. Allow Motion and Orientation access for this site in "
                           "the browser settings"),
    "why.no_camera": N_("this browser gives no camera to web pages. Open the page over https, in Chrome or Safari"),
    "why.camera_denied": N_("the camera was not allowed. Allow the camera for this site in the browser settings, "
                            "then tap Start again"),
    "why.camera_failed": N_("the camera could not be opened ({error})"),
    "why.no_motion": N_("this browser gives no motion sensor readings"),
    # what this phone's browser lacks (said once)
    "note.title": N_("About this phone"),
    "note.vibrate": N_("This phone's browser cannot vibrate (iPhones cannot from a web page): you will hear every "
                       "instruction, but you will not feel the tape."),
    "note.wakelock": N_("This browser cannot keep the screen on: turn off auto-lock in the phone's settings, or "
                        "guidance stops when the screen turns off."),
    "note.speech": N_("This browser cannot speak: your screen reader will read the guidance."),
    "note.barometer": N_("This browser gives web pages no barometer: after a lift or stairs, the floor is confirmed "
                         "when the camera reads a marker on the floor there."),
    "note.barometer_silent": N_("This phone's barometer gives no readings to this page: after a lift or stairs, the "
                                "floor is confirmed when the camera reads a marker on the floor there."),
    "note.barometer_said": N_("The barometer gives no readings: the floor is confirmed by the floor markers."),
    "note.wakelock_denied": N_("This browser did not let the page keep the screen on: touch the screen now and then, "
                               "or turn off auto-lock."),
    "note.wakelock_said": N_("The screen may turn off. Keep it on by touching it now and then."),
    # destination screen
    "dest.title": N_("Where do you want to go?"),
    "dest.hint": N_("Choose a destination. You can change it later."),
    "dest.needs": N_("Route needs between floors"),
    "dest.current": N_("current destination"),
    "dest.place_level": N_("{name}, {level}"),
    "dest.back": N_("Back to guidance"),
    # recording consent
    "consent.title": N_("This walk will be recorded"),
    "consent.text": N_("The venue records walks to improve its guidance: the camera pictures of the floor and the "
                       "phone's motion sensors are stored on the venue's computer, without your name and without "
                       "sound."),
    "consent.yes": N_("I agree, start guiding"),
    "consent.no": N_("Do not record, stop"),
    "consent.refused": N_("Nothing was recorded. Ask the staff if you want to be guided without recording."),
    # walk screen
    "walk.title": N_("Guiding you"),
    "walk.title_to": N_("Guiding you to {destination}"),
    "walk.last": N_("Last instruction"),
    "walk.starting": N_("Starting…"),
    "walk.tape": N_("Tape"),
    "walk.tape_not_yet": N_("not seen yet"),
    "walk.tape_seen": N_("seen"),
    "walk.tape_not_seen": N_("not seen"),
    "walk.tape_disconnected": N_("unknown while disconnected"),
    "walk.distance": N_("Distance left"),
    "walk.unknown": N_("unknown"),
    "walk.metres": N_("{n} metres"),
    "walk.floor": N_("Floor"),
    "walk.floor_not_yet": N_("not known yet"),
    "walk.floor_not_confirmed": N_("not confirmed yet"),
    "walk.connection": N_("Connection"),
    "walk.connecting": N_("connecting"),
    "walk.connected": N_("connected"),
    "walk.reconnecting": N_("lost, reconnecting"),
    "walk.repeat": N_("Repeat last instruction"),
    "walk.where": N_("Where am I?"),
    "walk.pause": N_("Pause guidance"),
    "walk.resume": N_("Resume guidance"),
    "walk.change": N_("Change destination"),
    "walk.stop": N_("Stop guidance"),
    # what the page says by itself while walking
    "say.lost": N_("Connection lost, stand still."),
    "say.back": N_("Connection back."),
    "say.expired": N_("Connection back, but the walk could not be resumed. Choose your destination again."),
    "say.paused": N_("Guidance paused. Tap Resume guidance to go on."),
    "say.resumed": N_("Guidance resumed."),
    "say.stopped": N_("Guidance stopped."),
    "say.no_repeat": N_("There is no instruction to repeat yet."),
    "say.not_connected": N_("Not connected: I cannot tell where you are now."),
    "say.unreadable": N_("The server sent something unreadable ({error})."),
    # end screen
    "end.stopped": N_("Guidance stopped"),
    "end.cannot": N_("Cannot guide"),
    "end.arrived": N_("You have arrived at {destination}"),
    "end.off": N_("The camera and the motion sensors are off. To be guided again, choose a destination."),
    "end.replaced": N_("This walk goes on in another page or tab; this one has stopped."),
    "end.server_stopped": N_("The venue's guide server has stopped. Ask the staff."),
    "end.sensors_failed": N_("The sensors could not be started: {why}. {hint}"),
    "end.retry_hint": N_("Tap Try again to start them again. If that fails too, this phone's browser does not give "
                         "its camera or motion sensors to web pages: try Chrome or Safari, or ask the staff."),
    "end.retrying": N_("Trying again to start the camera and the motion sensors."),
    "end.still_cannot": N_("Still cannot guide: {why}. {hint}"),
    "end.retry": N_("Try again"),
    "end.again": N_("Choose another destination"),
    "end.finish": N_("Finish and turn off the camera"),
}

_ELEMENT = re.compile(r'(<(\w+)\b[^>]*?\bdata-msg="([\w.]+)"[^>]*>)(</\2>)')
_HTML_LANG = re.compile(r'<html lang="[^"]*">')


@lru_cache(maxsize=None)
def _table(lang: str) -> tuple[tuple[str, str], ...]:
    t = tr(lang)
    return tuple((key, t.gettext(msg)) for key, msg in PAGE_MESSAGES.items())


def page_messages(lang: str) -> dict[str, str]:
    """Every message of the page in ``lang`` (a language without a catalogue: English)."""
    return dict(_table(base_language(lang) if supported(lang) else "en"))


def page_language(accept: str, offered: tuple[str, ...], default: str) -> str:
    """The language to show the page in before a session: the first of the browser's
    ``Accept-Language`` languages (by weight) that the venue offers (``offered``, the navigator
    speaking it), else ``default`` (``serve --lang`` or the venue's)."""
    tags = []
    for i, part in enumerate(accept.split(",")):
        tag, _, params = part.strip().partition(";")
        q = 1.0
        if params.strip().startswith("q="):
            try:
                q = float(params.strip()[2:])
            except ValueError:
                q = 0.0
        if tag and tag != "*" and q > 0:
            tags.append((-q, i, tag))
    for _, _, tag in sorted(tags):
        base = base_language(tag)
        for code in offered:
            if base_language(code) == base and supported(code):
                return code
    return default


def render_page(template: str, lang: str) -> str:
    """``index.html`` in ``lang``: ``<html lang>``, each (empty) ``data-msg`` element's text, and
    the message table for the scripts."""
    messages = page_messages(lang)

    def fill(m: re.Match) -> str:
        return m.group(1) + html.escape(messages[m.group(3)], quote=False) + m.group(4)

    out = _HTML_LANG.sub(f'<html lang="{html.escape(lang)}">', template, count=1)
    out = _ELEMENT.sub(fill, out)
    table = json.dumps({"lang": lang, "messages": messages}, ensure_ascii=False).replace("</", "<\\/")
    return out.replace("</head>", f'  <script id="page-messages" type="application/json">{table}</script>\n</head>', 1)
