"""Live protocol 1 (``PROTOCOL.md`` beside this file): limits, message parsing and validation.

Every client message goes through here before a session sees it: :func:`parse_text` turns a
WebSocket text message into a typed value (:class:`Hello`, :class:`ImuBatch`, :class:`Control`,
...) and :func:`parse_frame` a binary one into a :class:`FrameMsg`, or they raise
:class:`ProtocolError` with the code and the sentence the client is sent. Nothing here touches a
socket, a file or the navigator. The image size of a frame is read from its JPEG (SOFn marker) or
PNG (IHDR) header, so a small message that would decode to a huge image is refused before it is
decoded.
"""

from __future__ import annotations

import json
import math
import struct
from dataclasses import dataclass
from typing import Any

from runtime.guidance.i18n import N_

__all__ = ["PROTOCOL", "Limits", "ProtocolError", "Hello", "CameraSpec", "ImuBatch", "FrameMsg", "Control",
           "Destination", "Orientation", "Ping", "PressureBatch", "PROFILE_IDS", "MAX_PRESSURE_BATCH", "parse_text", "parse_frame", "image_size", "FRAME_MAGIC",
           "FRAME_HEADER", "CONTROL_ACTIONS", "ORIENTATIONS"]

PROTOCOL = 1
FRAME_MAGIC = b"ARF1"
FRAME_HEADER = struct.Struct("<4sdHH")  # magic, t_ms, width, height: 16 bytes
CONTROL_ACTIONS = ("repeat", "where", "pause", "resume", "stop")
ORIENTATIONS = ("portrait", "portrait-primary", "portrait-secondary", "landscape", "landscape-primary",
                "landscape-secondary")
MAX_BRACKETS_PER_SAMPLE = 2  # ['s and {'s per IMU sample a message may have (an IMU row has one)
HARD_MESSAGE_BYTES = 1 << 20  # [bytes] aiohttp closes the socket (1009) above this
MAX_STRING = 200  # [chars] device strings, ids
CAMERA_W = (16, 1280)  # [px] allowed frame width
CAMERA_H = (16, 960)  # [px] allowed frame height
FOV_DEG = (20.0, 120.0)  # [deg] horizontal field of view
HEIGHT_M = (0.3, 2.5)  # [m] camera height above the floor
PITCH_DEG = (-10.0, 80.0)  # [deg] phone tilt
ABS_ACCEL = 1000.0  # [m/s^2] beyond this an accelerometer value is not a phone's
ABS_GYRO = 100.0  # [rad/s] beyond this a gyroscope value is not a phone's
ABS_T_MS = 1e13  # [ms] client times beyond this (300 years) are not a clock
PRESSURE_HPA = (300.0, 1100.0)  # [hPa] a barometer reading outside this is not air pressure on Earth's surface
MAX_PRESSURE_BATCH = 100  # [readings] in one pressure message at most
PROFILE_IDS = ("shortest", "avoid-stairs", "avoid-escalators", "lift-only")  # runtime.venue.levelroute.PROFILES


@dataclass(frozen=True)
class Limits:
    """What the server accepts from one session (sent in ``welcome.limits``)."""

    max_text_bytes: int = 65536
    max_frame_bytes: int = 262144
    max_frame_hz: float = 30.0
    max_imu_batch: int = 400
    max_imu_hz: float = 500.0
    max_text_hz: float = 60.0
    max_pressure_hz: float = 50.0
    frame_width: int = 192
    frame_height: int = 144
    jpeg_quality: float = 0.8
    imu_batch_ms: int = 50
    max_frame_wait_ms: float = 150.0
    max_frame_backlog: int = 3
    lag_warn_s: float = 2.0
    admit_lag_s: float = 1.0
    state_hz: float = 2.0
    resume_grace_s: float = 60.0

    def to_dict(self) -> dict[str, Any]:
        """The ``welcome.limits`` object."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


class ProtocolError(Exception):
    """A client message the server refuses: ``code`` and ``message`` go to the client as ``error``.

    A message the visitor hears (a fatal one, ``no_route``) is an English gettext message marked
    with ``N_`` and its ``fields`` (``str.format`` names; each field a text already in the
    visitor's language, or a number): :meth:`to_message` says it in the session's language
    (``lang``, or the one the error was raised with). ``message`` is always the English text.
    """

    def __init__(self, code: str, message: str, fatal: bool = False, *, fields: dict[str, Any] | None = None,
                 lang: str = "", **extra: Any) -> None:
        self.template = message
        self.fields = dict(fields or {})
        self.message = message.format(**self.fields) if self.fields else message
        super().__init__(self.message)
        self.code = code
        self.fatal = fatal
        self.lang = lang  # the language to say it in when the sender knows none (the hello's, for a bad one)
        self.extra = extra

    def text(self, lang: str | None = None) -> str:
        """The message in ``lang`` (default: the error's own; English without a catalogue entry)."""
        lang = lang or self.lang
        if not lang:
            return self.message
        from runtime.guidance.i18n import tr

        said = tr(lang).gettext(self.template)
        return said.format(**self.fields) if self.fields else said

    def to_message(self, lang: str | None = None) -> dict[str, Any]:
        """The ``error`` message, its text in ``lang`` (the session's language) where it is translated."""
        return {"type": "error", "code": self.code, "message": self.text(lang), "fatal": self.fatal, **self.extra}


@dataclass(frozen=True)
class CameraSpec:
    """``hello.camera``: the frame size and what the client knows of its camera (None: unknown)."""

    width: int
    height: int
    fov_deg: float | None = None
    height_m: float | None = None
    pitch_deg: float | None = None
    intrinsics: tuple[float, float, float, float] | None = None  # fx, fy, cx, cy [px]


@dataclass(frozen=True)
class Hello:
    """The first message of a connection."""

    venue: str
    camera: CameraSpec
    t_ms: float
    destination: str | None = None
    start: str | None = None
    device: dict | None = None
    orientation: str = ""
    t0_ms: float | None = None
    lang: str = ""
    resume: str | None = None
    stats: bool = False
    profile: str | None = None  # the visitor's route needs (a venue with levels); None: "shortest"


@dataclass(frozen=True)
class ImuBatch:
    """IMU rows ``(t_ms, ax, ay, az, gx, gy, gz)``, client clock, Android axes, m/s^2 and rad/s."""

    rows: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class FrameMsg:
    """One binary camera frame: capture time (client clock) and the encoded image."""

    t_ms: float
    width: int
    height: int
    data: bytes


@dataclass(frozen=True)
class Control:
    action: str


@dataclass(frozen=True)
class Destination:
    id: str
    profile: str | None = None  # the route needs chosen with it (None: as before)


@dataclass(frozen=True)
class PressureBatch:
    """Barometer readings ``(t_ms, hpa)``, client clock, oldest first."""

    rows: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Orientation:
    value: str


@dataclass(frozen=True)
class Ping:
    t_ms: float


# ----------------------------------------------------------------------------- field checks


def _bad(message: str) -> ProtocolError:
    return ProtocolError("bad_message", message)


def _number(obj: dict, key: str, lo: float, hi: float, *, required: bool = True, where: str = "") -> float | None:
    value = obj.get(key)
    name = f"{where}{key}"
    if value is None:
        if required:
            raise _bad(f"'{name}' is missing: it must be a number")
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _bad(f"'{name}' must be a number, not {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value) or not lo <= value <= hi:
        raise ProtocolError("bad_value", f"'{name}' is {value}, outside {lo:g}..{hi:g}")
    return value


def _string(obj: dict, key: str, *, required: bool = False, where: str = "") -> str | None:
    value = obj.get(key)
    if value is None:
        if required:
            raise _bad(f"'{where}{key}' is missing")
        return None
    if not isinstance(value, str):
        raise _bad(f"'{where}{key}' must be a string, not {type(value).__name__}")
    if len(value) > MAX_STRING or any(ord(c) < 32 for c in value):
        raise ProtocolError("bad_value", f"'{where}{key}' is longer than {MAX_STRING} characters or has control characters")
    return value


def _camera(raw: Any) -> CameraSpec:
    if not isinstance(raw, dict):
        raise _bad("'camera' must be an object {width, height, fov_deg}")
    w = _number(raw, "width", *CAMERA_W, where="camera.")
    h = _number(raw, "height", *CAMERA_H, where="camera.")
    if w != int(w) or h != int(h):
        raise ProtocolError("bad_value", "camera.width and camera.height must be whole pixels")
    k = [_number(raw, key, -1e5, 1e5, required=False, where="camera.") for key in ("fx", "fy", "cx", "cy")]
    intrinsics = None
    if all(v is not None for v in k):
        if k[0] <= 0 or k[1] <= 0:
            raise ProtocolError("bad_value", "camera.fx and camera.fy must be positive")
        intrinsics = tuple(k)
    return CameraSpec(int(w), int(h), _number(raw, "fov_deg", *FOV_DEG, required=False, where="camera."),
                      _number(raw, "height_m", *HEIGHT_M, required=False, where="camera."),
                      _number(raw, "pitch_deg", *PITCH_DEG, required=False, where="camera."), intrinsics)


def _device(raw: Any) -> dict | None:
    if raw is None:
        return None
    if not isinstance(raw, dict):
        raise _bad("'device' must be an object of strings {model, platform, user_agent}")
    out = {}
    for key in ("model", "platform", "user_agent"):
        value = _string(raw, key, where="device.")
        if value is not None:
            out[key] = value
    return out


def _hello(obj: dict) -> Hello:
    version = obj.get("protocol")
    if version != PROTOCOL or isinstance(version, bool):
        lang = obj.get("lang") if isinstance(obj.get("lang"), str) else ""
        raise ProtocolError("bad_version", N_("this server speaks protocol {protocol}, the page sent {version}: "
                                              "reload the page"), fatal=True,
                            fields={"protocol": PROTOCOL, "version": repr(version)}, lang=lang[:16], supported=[PROTOCOL])
    orientation = _string(obj, "orientation") or ""
    if orientation and orientation not in ORIENTATIONS:
        raise ProtocolError("bad_value", f"orientation {orientation!r} is not one of {', '.join(ORIENTATIONS)}")
    stats = obj.get("stats", False)
    return Hello(
        venue=_string(obj, "venue", required=True), camera=_camera(obj.get("camera")),
        t_ms=_number(obj, "t_ms", -ABS_T_MS, ABS_T_MS), destination=_string(obj, "destination"),
        start=_string(obj, "start"), device=_device(obj.get("device")), orientation=orientation,
        t0_ms=_number(obj, "t0_ms", -ABS_T_MS, ABS_T_MS, required=False), lang=_string(obj, "lang") or "",
        resume=_string(obj, "resume"), stats=stats is True, profile=_profile(obj))


def _profile(obj: dict) -> str | None:
    value = _string(obj, "profile")
    if value is not None and value not in PROFILE_IDS:
        raise ProtocolError("bad_value", f"profile {value!r} is not one of {', '.join(PROFILE_IDS)}")
    return value


def _pressure(obj: dict) -> PressureBatch:
    samples = obj.get("samples")
    if not isinstance(samples, list):
        raise _bad("'samples' must be a list of [t_ms, hpa] rows")
    if len(samples) > MAX_PRESSURE_BATCH:
        raise ProtocolError("too_big", f"a pressure batch has {len(samples)} readings, more than {MAX_PRESSURE_BATCH}")
    rows = []
    for i, row in enumerate(samples):
        if (type(row) is not list or len(row) != 2
                or any(type(v) is not float and type(v) is not int for v in row)):
            raise ProtocolError("bad_value", f"pressure reading {i} is not a row of 2 numbers [t_ms, hpa]")
        t, hpa = float(row[0]), float(row[1])
        if not (math.isfinite(t) and math.isfinite(hpa) and -ABS_T_MS <= t <= ABS_T_MS
                and PRESSURE_HPA[0] <= hpa <= PRESSURE_HPA[1]):
            raise ProtocolError("bad_value", f"pressure reading {i} is not finite or outside {PRESSURE_HPA[0]:g}.."
                                f"{PRESSURE_HPA[1]:g} hPa; the batch is dropped")
        rows.append((t, hpa))
    return PressureBatch(tuple(rows))


def _imu(obj: dict, limits: Limits) -> ImuBatch:
    samples = obj.get("samples")
    if not isinstance(samples, list):
        raise _bad("'samples' must be a list of [t_ms, ax, ay, az, gx, gy, gz] rows")
    if len(samples) > limits.max_imu_batch:
        raise ProtocolError("too_big", f"an IMU batch has {len(samples)} samples, more than {limits.max_imu_batch}: "
                            "send smaller batches more often")
    rows = []
    for i, row in enumerate(samples):
        # (the per-sample cost of every phone's 100 Hz stream: plain type checks, one finiteness test
        # of the sum (NaN or infinity anywhere makes it non-finite), the exact reason only on failure)
        if type(row) is not list or len(row) != 7:
            raise ProtocolError("bad_value", f"IMU sample {i} is not a row of 7 numbers [t_ms, ax, ay, az, gx, gy, gz]")
        for v in row:
            if type(v) is not float and type(v) is not int:  # (JSON gives only these; a bool is neither)
                raise ProtocolError("bad_value", f"IMU sample {i} has a value that is not a number")
        try:
            t, ax, ay, az, gx, gy, gz = map(float, row)
        except OverflowError:  # an integer too big for a float
            raise ProtocolError("bad_value", f"IMU sample {i} is out of range; the batch is dropped") from None
        if not (math.isfinite(t + ax + ay + az + gx + gy + gz) and -ABS_T_MS <= t <= ABS_T_MS
                and -ABS_ACCEL <= ax <= ABS_ACCEL and -ABS_ACCEL <= ay <= ABS_ACCEL and -ABS_ACCEL <= az <= ABS_ACCEL
                and -ABS_GYRO <= gx <= ABS_GYRO and -ABS_GYRO <= gy <= ABS_GYRO and -ABS_GYRO <= gz <= ABS_GYRO):
            if not all(math.isfinite(v) for v in (t, ax, ay, az, gx, gy, gz)):
                raise ProtocolError("bad_value", f"IMU sample {i} has a NaN or infinite value; the batch is dropped")
            raise ProtocolError("bad_value", f"IMU sample {i} is out of range (|a| <= {ABS_ACCEL:g} m/s^2, "
                                f"|g| <= {ABS_GYRO:g} rad/s); the batch is dropped")
        rows.append((t, ax, ay, az, gx, gy, gz))
    return ImuBatch(tuple(rows))


def parse_text(text: str, limits: Limits) -> Hello | ImuBatch | Control | Destination | Orientation | Ping:
    """One client text message as a typed value.

    Raises:
        ProtocolError: too big, not JSON, not an object, unknown type, or a bad field.
    """
    if len(text) > limits.max_text_bytes or len(text.encode("utf-8", "surrogatepass")) > limits.max_text_bytes:
        raise ProtocolError("too_big", f"a text message is over {limits.max_text_bytes} bytes; it is dropped")
    if text.count("[") + text.count("{") > MAX_BRACKETS_PER_SAMPLE * limits.max_imu_batch + 16:
        # (never let json.loads hit Python's recursion limit: a RecursionError caught in C leaves
        # CPython 3.11's compiler with a wrong depth count, and later imports fail with SystemError)
        raise ProtocolError("bad_json", "a message has more nested lists and objects than any of protocol 1; "
                            "it is dropped")
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError):
        raise ProtocolError("bad_json", "a message is not valid JSON; it is dropped") from None
    if not isinstance(obj, dict):
        raise ProtocolError("bad_json", "a message must be a JSON object with a 'type'")
    kind = obj.get("type")
    if kind == "imu":
        return _imu(obj, limits)
    if kind == "hello":
        return _hello(obj)
    if kind == "control":
        action = obj.get("action")
        if action not in CONTROL_ACTIONS:
            raise _bad(f"control action {action!r} is not one of {', '.join(CONTROL_ACTIONS)}")
        return Control(action)
    if kind == "destination":
        return Destination(_string(obj, "id", required=True), _profile(obj))
    if kind == "pressure":
        return _pressure(obj)
    if kind == "orientation":
        value = _string(obj, "value", required=True)
        if value not in ORIENTATIONS:
            raise ProtocolError("bad_value", f"orientation {value!r} is not one of {', '.join(ORIENTATIONS)}")
        return Orientation(value)
    if kind == "ping":
        return Ping(_number(obj, "t_ms", -ABS_T_MS, ABS_T_MS))
    shown = kind if isinstance(kind, str) and len(kind) <= 40 else type(kind).__name__
    raise _bad(f"unknown message type {shown!r} (protocol {PROTOCOL}: hello, imu, pressure, destination, control, "
               "orientation, ping)")


def parse_frame(data: bytes, limits: Limits) -> FrameMsg:
    """One binary frame message (``ARF1`` header + JPEG or PNG).

    Raises:
        ProtocolError: too big, a bad header, or an image whose own size differs from the header's.
    """
    if len(data) > limits.max_frame_bytes + FRAME_HEADER.size:
        raise ProtocolError("too_big", f"a frame of {len(data)} bytes is over {limits.max_frame_bytes}; it is dropped")
    if len(data) < FRAME_HEADER.size + 8:
        raise ProtocolError("bad_frame", "a binary message is shorter than the 16-byte ARF1 header and an image")
    magic, t_ms, width, height = FRAME_HEADER.unpack_from(data)
    if magic != FRAME_MAGIC:
        raise ProtocolError("bad_frame", "a binary message does not start with the ARF1 frame header")
    if not math.isfinite(t_ms) or abs(t_ms) > ABS_T_MS:
        raise ProtocolError("bad_value", f"a frame's capture time {t_ms} is not a clock time in ms")
    image = data[FRAME_HEADER.size:]
    size = image_size(image)
    if size is None:
        raise ProtocolError("bad_frame", "a frame is neither a JPEG nor a PNG image (or its header is cut)")
    if size != (width, height):
        raise ProtocolError("bad_frame", f"a frame's header says {width}x{height} but its image is {size[0]}x{size[1]}")
    return FrameMsg(t_ms, width, height, image)


def image_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from a JPEG's SOFn segment or a PNG's IHDR, without decoding; None if neither."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR" and len(data) >= 24:
        w, h = struct.unpack(">II", data[16:24])
        return w, h
    if data[:2] != b"\xff\xd8":
        return None
    i, n = 2, len(data)
    while i + 4 <= n:
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:  # no length
            i += 2
            continue
        length = struct.unpack(">H", data[i + 2:i + 4])[0]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            if i + 9 > n:
                return None
            h, w = struct.unpack(">HH", data[i + 5:i + 9])
            return w, h
        if length < 2:
            return None
        i += 2 + length
    return None
