"""The aiohttp application of ``arianna serve``: pages, the venue API and the session WebSocket.

:class:`Server` holds the served venues (read-only), the sessions by token, the worker pool the
navigators run on, and one ticker task (every 50 ms: merge timeouts; every 1 / state_hz s: the
``state`` of every attached session; resume grace). :class:`Connection` is one socket's outbox: a
bounded queue drained by its own task, so a client that never reads fills only its own queue and
is then disconnected (its session waits for a resume), and nobody else waits for it.
"""

from __future__ import annotations

import asyncio
import html
import json
import logging
import secrets
import time
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSCloseCode, WSMsgType, web

from runtime.errors import AriannaError
from runtime.guidance.i18n import LANGUAGES, N_, base_language, supported, tr
from runtime.serve.page_text import page_language, page_messages, render_page
from runtime.serve.protocol import (HARD_MESSAGE_BYTES, PROTOCOL, Control, Destination, Hello, ImuBatch, Limits,
                                    Orientation, Ping, PressureBatch, ProtocolError, parse_frame, parse_text)
from runtime.serve.session import Session
from runtime.serve.venues import ServedVenue
from runtime.serve.workers import make_walks
from runtime.venue.i18n import text_in

__all__ = ["Server", "Connection", "WEB_DIR"]

log = logging.getLogger("arianna.serve")

WEB_DIR = Path(__file__).resolve().parent / "web"
HELLO_TIMEOUT_S = 10.0  # [s] for the first message
TICK_S = 0.05  # [s] ticker period
OUTBOX_MAX = 256  # [messages] queued for one client at most
SEND_TIMEOUT_S = 10.0  # [s] one send may block this long (a client that does not read)
CLOSE_REPLACED = 4001


class Connection:
    """One WebSocket's outbox (bounded; its own sender task)."""

    def __init__(self, ws: web.WebSocketResponse) -> None:
        self.ws = ws
        self.queue: asyncio.Queue = asyncio.Queue(OUTBOX_MAX)
        self.closing = False
        self.task = asyncio.get_running_loop().create_task(self._run())

    def send(self, msg: dict) -> None:
        if self.closing:
            return
        try:
            self.queue.put_nowait(json.dumps(msg, ensure_ascii=False, allow_nan=False))
        except asyncio.QueueFull:
            log.warning("a client does not read its messages: disconnected")
            self.close(WSCloseCode.POLICY_VIOLATION, b"not reading")

    def close(self, code: int = WSCloseCode.OK, message: bytes = b"") -> None:
        """Send what is queued, then close (without waiting for the caller)."""
        if self.closing:
            return
        self.closing = True
        try:
            self.queue.put_nowait((code, message))
        except asyncio.QueueFull:
            self.task.cancel()
            asyncio.get_running_loop().create_task(self._force_close(code, message))

    async def _force_close(self, code: int, message: bytes) -> None:
        try:
            await asyncio.wait_for(self.ws.close(code=code, message=message), 2.0)
        except (asyncio.TimeoutError, ConnectionError, RuntimeError):
            pass
        finally:
            if self.ws._req is not None and self.ws._req.transport is not None:
                self.ws._req.transport.abort()

    async def _run(self) -> None:
        try:
            while True:
                item = await self.queue.get()
                if isinstance(item, tuple):
                    await asyncio.wait_for(self.ws.close(code=item[0], message=item[1]), SEND_TIMEOUT_S)
                    return
                await asyncio.wait_for(self.ws.send_str(item), SEND_TIMEOUT_S)
        except asyncio.TimeoutError:
            log.warning("a client stopped reading for %.0f s: disconnected", SEND_TIMEOUT_S)
            self.closing = True
            await self._force_close(WSCloseCode.POLICY_VIOLATION, b"not reading")
        except (ConnectionError, RuntimeError):
            self.closing = True


class Server:
    """Everything ``arianna serve`` runs; :meth:`app` is the aiohttp application."""

    def __init__(self, venues: dict[str, ServedVenue], *, limits: Limits | None = None, max_sessions: int = 25,
                 record_dir: Path | None = None, workers: int | None = None, processes: int = 0,
                 hello_timeout_s: float = HELLO_TIMEOUT_S, max_connections: int | None = None,
                 camera_file=None, language: str | None = None) -> None:
        self.venues = venues
        self.camera_file = camera_file  # arianna serve --camera: a CameraFile for hellos without intrinsics
        self.language = language  # ``arianna serve --lang``: sessions are spoken in it unless the visitor's page asks
        # for another of the venue's languages (None: each venue's own)
        self.limits = limits or Limits()
        self.max_sessions = max_sessions
        self.record_dir = Path(record_dir) if record_dir is not None else None
        self.walks = make_walks(venues, processes=processes, threads=workers)
        self.hello_timeout_s = hello_timeout_s
        # open WebSockets at most (sessions, resumes overlapping a dead socket, pages waiting to say hello):
        # thousands of idle connections cannot pile up tasks and buffers
        self.max_connections = max_connections or 4 * max_sessions + 64
        self.sessions: dict[str, Session] = {}
        self.conns: dict[str, Connection] = {}  # token -> attached connection
        self.sockets: set[web.WebSocketResponse] = set()
        self.recordings: list[Path] = []
        self._ticker: asyncio.Task | None = None

    # ------------------------------------------------------------------ app

    def app(self) -> web.Application:
        app = web.Application(client_max_size=64 * 1024)
        app.router.add_get("/", self.index)
        app.router.add_get("/v/{venue}", self.venue_page)
        app.router.add_get("/api/venues", self.api_venues)
        app.router.add_get("/api/venues/{venue}", self.api_venue)
        app.router.add_get("/api/messages/{lang}", self.api_messages)
        app.router.add_get("/ws", self.websocket)
        if WEB_DIR.is_dir():
            app.router.add_static("/static", WEB_DIR, show_index=False, follow_symlinks=False)
        app.on_startup.append(self._startup)
        app.on_shutdown.append(self._shutdown)
        return app

    async def _startup(self, app: web.Application) -> None:
        loop = asyncio.get_running_loop()
        self.walks.warm_up()  # imports before the first visitor needs them, without delaying the start
        self._ticker = loop.create_task(self._tick())

    async def _shutdown(self, app: web.Application) -> None:
        if self._ticker is not None:
            self._ticker.cancel()
        await asyncio.gather(*(s.end("shutdown") for s in list(self.sessions.values())), return_exceptions=True)
        for s in list(self.sessions.values()):
            self._forget(s)
        for ws in list(self.sockets):
            await ws.close(code=WSCloseCode.GOING_AWAY, message=b"server shutdown")
        await asyncio.get_running_loop().run_in_executor(None, self.walks.shutdown)

    # ------------------------------------------------------------------ HTTP

    async def index(self, request: web.Request) -> web.Response:
        """The list of venues, in the browser's language when the navigator speaks it (each venue's
        name in it where the venue has one)."""
        lang = page_language(request.headers.get("Accept-Language", ""), LANGUAGES, self.language or "en")
        t = tr(lang)
        title, heading = t.gettext("ARIANNA venues"), t.gettext("Choose a venue")
        items = "".join(f'<li><a href="/v/{html.escape(v.id)}">'
                        f'{html.escape(text_in(v.venue, "name", lang, v.language) or v.id)}</a></li>'
                        for v in self.venues.values())
        body = (f'<!doctype html><html lang="{html.escape(lang)}"><head><meta charset="utf-8"><meta name="viewport" '
                f'content="width=device-width, initial-scale=1"><title>{html.escape(title)}'
                f'</title></head><body><main><h1>{html.escape(heading)}</h1><ul>{items}</ul>'
                f'</main></body></html>')
        return web.Response(text=body, content_type="text/html", headers={"Content-Language": lang,
                                                                          "Vary": "Accept-Language"})

    async def venue_page(self, request: web.Request) -> web.StreamResponse:
        vid = request.match_info["venue"]
        if vid not in self.venues:
            raise web.HTTPNotFound(text=f"This server does not serve a venue {vid!r}.")
        page = WEB_DIR / "index.html"
        if not page.is_file():
            return web.Response(status=503, text="The visitor page (runtime/serve/web/index.html) is not installed.")
        served = self.venues[vid]
        lang = page_language(",".join(x for x in (request.query.get("lang", ""), request.headers.get("Accept-Language", ""))
                                      if x), served.venue.spoken_languages, self._lang(served))
        body = render_page(page.read_text(encoding="utf-8"), lang)
        return web.Response(text=body, content_type="text/html", headers={"Cache-Control": "no-cache",
                                                                          "Content-Language": lang,
                                                                          "Vary": "Accept-Language"})

    async def api_venues(self, request: web.Request) -> web.Response:
        return web.json_response({"protocol": PROTOCOL, "venues": [v.summary(self._lang(v)) for v in self.venues.values()]})

    async def api_venue(self, request: web.Request) -> web.Response:
        served = self.venues.get(request.match_info["venue"])
        if served is None:
            err = {"code": "unknown_venue", "message": f"no venue {request.match_info['venue']!r} here"}
            return web.json_response({"error": err}, status=404)
        asked = request.query.get("lang")  # the page's language: the venue's texts in it when it has them
        lang = served.session_language(asked, self.language) if asked else self._lang(served)
        return web.json_response(served.summary(lang))

    async def api_messages(self, request: web.Request) -> web.Response:
        """The visitor page's own words in a language (:mod:`runtime.serve.page_text`)."""
        lang = request.match_info["lang"]
        if not supported(lang):
            err = {"code": "unknown_language", "message": f"the page has no words in {lang[:16]!r}; "
                   f"it has: {', '.join(LANGUAGES)}"}
            return web.json_response({"error": err}, status=404)
        return web.json_response({"lang": base_language(lang), "messages": page_messages(lang)},
                                 headers={"Cache-Control": "max-age=300"})

    # ------------------------------------------------------------------ WebSocket

    async def websocket(self, request: web.Request) -> web.StreamResponse:
        origin = request.headers.get("Origin")
        if origin is not None and urlsplit(origin).netloc.lower() != (request.host or "").lower():
            raise web.HTTPForbidden(text="This page may not open a session here (the Origin is another site).")
        if len(self.sockets) >= self.max_connections:
            raise web.HTTPServiceUnavailable(text="Too many connections; try again in a minute.",
                                             headers={"Retry-After": "30"})
        ws = web.WebSocketResponse(max_msg_size=HARD_MESSAGE_BYTES, heartbeat=20.0, compress=False)
        await ws.prepare(request)
        self.sockets.add(ws)
        conn = Connection(ws)
        session: Session | None = None
        try:
            session = await self._first(ws, conn)
            if session is not None:
                await self._serve(ws, conn, session)
        finally:
            self.sockets.discard(ws)
            if session is not None and self.conns.get(session.token) is conn:
                del self.conns[session.token]
                session.detach(time.monotonic())
            conn.close()
            try:
                await asyncio.wait_for(asyncio.shield(conn.task), SEND_TIMEOUT_S + 1.0)
            except (asyncio.TimeoutError, asyncio.CancelledError):
                pass
        return ws

    async def _first(self, ws: web.WebSocketResponse, conn: Connection) -> Session | None:
        """Wait for the hello (other messages before it are 'not_ready'); the session, or None."""
        deadline = time.monotonic() + self.hello_timeout_s
        lang = None  # the language of the visitor's page, once its hello is read
        while True:
            try:
                msg = await asyncio.wait_for(ws.receive(), max(0.0, deadline - time.monotonic()))
            except asyncio.TimeoutError:
                self._fatal(conn, ProtocolError("timeout", N_("no hello within {seconds} s"), fatal=True,
                                                fields={"seconds": f"{self.hello_timeout_s:g}"}, lang=self.language or ""))
                return None
            if msg.type in (WSMsgType.CLOSE, WSMsgType.CLOSING, WSMsgType.CLOSED, WSMsgType.ERROR):
                return None
            try:
                if msg.type != WSMsgType.TEXT:
                    raise ProtocolError("not_ready", "send hello first")
                hello = parse_text(msg.data, self.limits)
                if not isinstance(hello, Hello):
                    raise ProtocolError("not_ready", "send hello first")
                lang = self._hello_lang(hello)
                return await self._hello(hello, conn)
            except ProtocolError as err:
                if err.fatal:
                    self._fatal(conn, err, err.lang or lang or self.language)
                    return None
                conn.send(err.to_message(lang))

    async def _hello(self, hello: Hello, conn: Connection) -> Session:
        served = self.venues.get(hello.venue)
        if served is None:
            raise ProtocolError("unknown_venue", N_("this server serves {venues}, not {venue}"), fatal=True,
                                fields={"venues": ", ".join(self.venues), "venue": repr(hello.venue)},
                                venues=list(self.venues))
        now = time.monotonic()
        if hello.resume is not None:
            return self._resume(hello, served, conn, now)
        if sum(not s.ended for s in self.sessions.values()) >= self.max_sessions:
            raise ProtocolError("server_full", N_("all {n} places are taken; try again in a minute"), fatal=True,
                                fields={"n": self.max_sessions})
        if any(s.lag_s() > self.limits.admit_lag_s for s in self.sessions.values()):  # the walks under way come first
            raise ProtocolError("server_full", N_("the server is too busy to guide one more visitor now; "
                                                  "try again in a minute"), fatal=True)
        errors = []
        if hello.start is not None and not served.has_place(hello.start):
            errors.append(ProtocolError("unknown_place", f"{served.venue.name} has no place {hello.start!r}; "
                                        "the start is unknown until a floor marker is seen"))
            hello = _replace(hello, start=None)
        poi = served.poi(hello.destination) if hello.destination is not None else None
        if hello.destination is not None and poi is None:
            errors.append(ProtocolError("unknown_destination", f"{served.venue.name} has no destination "
                                        f"{hello.destination!r}; choose one of the list"))
        token = secrets.token_urlsafe(18)
        early: list[dict] = []  # what the walk says while it starts waits for the welcome (the protocol's first message)
        session = Session(token, served, hello, self.limits, self.walks, self.record_dir, early.append,
                          camera_file=self.camera_file)
        session.language = served.session_language(hello.lang, self.language)
        self.sessions[token] = session
        self.conns[token] = conn
        if poi is not None:
            try:
                await session.begin(poi.id, at_hello=True)
            except ProtocolError as err:  # no route under the visitor's needs: said after the welcome
                errors.append(err)
            except AriannaError as exc:
                errors.append(ProtocolError("bad_value", f"the walk cannot start: {exc.message}"))
        conn.send(self._welcome(session, resumed=False))
        for msg in early:
            conn.send(msg)
        session.send = conn.send
        for err in errors:
            conn.send(err.to_message(session.language))
        log.info("session %s: %s -> %s", token[:6], hello.start, session.destination)
        return session

    def _resume(self, hello: Hello, served: ServedVenue, conn: Connection, now: float) -> Session:
        session = self.sessions.get(hello.resume)
        if session is None or session.ended or session.served is not served:
            raise ProtocolError("bad_resume", N_("that session is over or unknown; start a new one"), fatal=True)
        old = self.conns.pop(session.token, None)
        if old is not None:
            old.close(CLOSE_REPLACED, b"replaced")
        session.resume(hello, conn.send, now)
        self.conns[session.token] = conn
        conn.send(self._welcome(session, resumed=True))
        conn.send(session.state())
        return session

    def _hello_lang(self, hello: Hello) -> str:
        """The language a hello's visitor is told things in: the session's would-be language (its
        page's, when the venue is spoken in it), else the page's when the navigator speaks it, else
        ``--lang``, else English."""
        served = self.venues.get(hello.venue)
        if served is not None:
            return served.session_language(hello.lang, self.language)
        return base_language(hello.lang) if supported(hello.lang) else (self.language or "")

    def _lang(self, served: ServedVenue) -> str:
        """The language of a venue's summary before a session: ``--lang`` when the venue is spoken in it."""
        return served.session_language(None, self.language)

    def _welcome(self, session: Session, resumed: bool) -> dict:
        cam = session.camera
        return {"type": "welcome", "protocol": PROTOCOL, "session": session.token, "resumed": resumed,
                "venue": session.served.summary(session.language), "destination": session.destination,
                "start": session.start,
                "recording": self.record_dir is not None,
                **({"profile": session.profile} if session.served.venue.levels else {}),
                "camera": {"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy, "cx": cam.cx,
                           "cy": cam.cy, "height_m": cam.height_m, "pitch_deg": cam.pitch_deg,
                           **({"dist": list(cam.dist)} if cam.distorted else {})},
                "limits": self.limits.to_dict()}

    async def _serve(self, ws: web.WebSocketResponse, conn: Connection, session: Session) -> None:
        async for msg in ws:
            if session.ended or conn.closing:
                break
            now = time.monotonic()
            try:
                if msg.type == WSMsgType.BINARY:
                    session.on_frame(parse_frame(msg.data, self.limits), now)
                elif msg.type == WSMsgType.TEXT:
                    session.check_text_rate(now)
                    await self._dispatch(session, parse_text(msg.data, self.limits), now)
                else:
                    break
            except ProtocolError as err:
                if err.fatal:
                    self._fatal(conn, err, session.language)
                    break
                session.error(err)
            except Exception:  # a bug: this session ends, the server goes on
                log.exception("session %s: message handling failed", session.token[:6])
                self._fatal(conn, ProtocolError("internal", N_("the server failed on this session; start again"), fatal=True),
                            session.language)
                await session.end("internal")
                break
            if session.ended:
                conn.close()
                self._forget(session)
                break

    async def _dispatch(self, session: Session, msg: object, now: float) -> None:
        if isinstance(msg, ImuBatch):
            session.on_imu(msg, now)
        elif isinstance(msg, PressureBatch):
            session.on_pressure(msg, now)
        elif isinstance(msg, Control):
            await session.on_control(msg)
        elif isinstance(msg, Destination):
            await session.on_destination(msg)
        elif isinstance(msg, Orientation):
            session.on_orientation(msg)
        elif isinstance(msg, Ping):
            session.estimator.add(now * 1000.0, msg.t_ms)
            session.send({"type": "pong", "t_ms": msg.t_ms, "server_t_s": round(now, 6)})
        elif isinstance(msg, Hello):
            raise ProtocolError("bad_message", "hello was already sent on this connection")

    def _fatal(self, conn: Connection, err: ProtocolError, lang: str | None = None) -> None:
        """Send a fatal error (in ``lang``, the visitor's language where known) and close."""
        conn.send(err.to_message(lang))
        code = WSCloseCode.TRY_AGAIN_LATER if err.code == "server_full" else (
            WSCloseCode.INTERNAL_ERROR if err.code == "internal" else WSCloseCode.POLICY_VIOLATION)
        conn.close(code, err.code.encode())

    def _forget(self, session: Session) -> None:
        self.sessions.pop(session.token, None)
        self.conns.pop(session.token, None)
        if session.recording_path is not None and session.recording_path.is_dir():
            self.recordings.append(session.recording_path)

    # ------------------------------------------------------------------ ticker

    async def _tick(self) -> None:
        period = 1.0 / self.limits.state_hz
        next_state = time.monotonic()
        while True:
            await asyncio.sleep(TICK_S)
            now = time.monotonic()
            send_state = now >= next_state
            if send_state:
                next_state = now + period
            for session in list(self.sessions.values()):
                try:
                    self._tick_one(session, now, send_state)
                except Exception:
                    log.exception("session %s: tick failed", session.token[:6])

    def _tick_one(self, session: Session, now: float, send_state: bool) -> None:
        if session.finished:
            self._forget(session)
            return
        if session.ended:
            return
        session.tick(now)
        if session.detached_at is not None:
            if now - session.detached_at > self.limits.resume_grace_s and not session.ending:
                asyncio.get_running_loop().create_task(session.end("grace"))  # the tick forgets it once finished
        elif send_state:
            session.send(session.state())


def _replace(hello: Hello, **changes) -> Hello:
    from dataclasses import replace

    return replace(hello, **changes)

