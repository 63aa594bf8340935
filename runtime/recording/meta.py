"""``meta.yaml`` of a recording: what recorded it, the IMU rate, the camera, the venue and route.

Layout (format version 1, see ``../shared/DESIGN.md``)::

    format: arianna-recording/1
    device: Galaxy S6
    source: sensorlogger            # simulator | sensorlogger | phyphox | csv | ...
    imu_rate_hz: 100.0
    camera: {width: 192, height: 144, fx: 150.0, fy: 150.0, cx: 95.5, cy: 71.5,
             height_m: 1.1, pitch_deg: 20.0}
    venue_id: demo-museum            # optional
    route: [entrance, hall, exit]    # optional
    extra: {missing: [gyro], ...}    # anything else (simulator scenario, seed, import notes)

Unknown top-level keys are kept in ``extra`` so that nothing is lost when a newer writer adds one.
``extra["missing"]`` lists sensors that the source did not record (their ``imu.csv`` columns are
written as 0, never NaN, so the reader's NaN rule still holds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from runtime.camera import CameraModel

__all__ = ["FORMAT", "RecordingMeta", "camera_from_dict", "meta_to_dict", "meta_from_dict"]

FORMAT = "arianna-recording/1"
_CAMERA_INT = ("width", "height")
_CAMERA_FLOAT = ("fx", "fy", "cx", "cy", "height_m", "pitch_deg")
_KNOWN = {"format", "device", "source", "imu_rate_hz", "camera", "venue_id", "route", "extra"}
#: physical ranges (low, high) a recording's values must lie in; outside them the file is wrong
IMU_RATE_RANGE_HZ = (1.0, 10_000.0)  # [Hz] phones give 50-500 Hz
IMAGE_SIDE_RANGE_PX = (8, 20_000)  # [px] width or height of the recorded frames
FOCAL_PER_WIDTH = (0.05, 20.0)  # [-] fx / width: a field of view from ~3 to ~170 degrees
HEIGHT_RANGE_M = (0.05, 5.0)  # [m] camera above the floor: a phone held in a hand
PITCH_RANGE_DEG = (-90.0, 90.0)  # [deg] from looking straight down to straight up


@dataclass(frozen=True)
class RecordingMeta:
    """Everything ``meta.yaml`` says about a recording.

    Attributes:
        format: format tag, always :data:`FORMAT` for this reader.
        device: phone model or "simulator".
        source: what produced it ("simulator", "sensorlogger", "phyphox", "csv", ...).
        imu_rate_hz: nominal IMU rate [Hz].
        camera: intrinsics and nominal height/pitch of the rear camera.
        venue_id: venue the walk took place in ("" when unknown).
        route: node ids of the walked route (may be empty).
        extra: anything else (scenario, seed, walker profile, ``missing`` sensors, import notes).
    """

    format: str = FORMAT
    device: str = ""
    source: str = ""
    imu_rate_hz: float = 100.0
    camera: CameraModel = field(default_factory=CameraModel)
    venue_id: str = ""
    route: tuple[str, ...] = ()
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def missing(self) -> tuple[str, ...]:
        """Sensors the source did not record (e.g. ``("gyro",)``); their columns hold 0."""
        return tuple(str(m) for m in self.extra.get("missing", ()) or ())


def meta_to_dict(meta: RecordingMeta) -> dict[str, Any]:
    """Plain dict for ``yaml.safe_dump``."""
    cam = meta.camera
    out: dict[str, Any] = {
        "format": meta.format,
        "device": meta.device,
        "source": meta.source,
        "imu_rate_hz": float(meta.imu_rate_hz),
        "camera": {
            "width": int(cam.width),
            "height": int(cam.height),
            **{k: float(getattr(cam, k)) for k in _CAMERA_FLOAT},
            **({"dist": [float(c) for c in cam.dist]} if cam.dist else {}),
        },
    }
    if meta.venue_id:
        out["venue_id"] = meta.venue_id
    if meta.route:
        out["route"] = [str(r) for r in meta.route]
    if meta.extra:
        out["extra"] = _plain(meta.extra)
    return out


def _plain(value: Any) -> Any:
    """Convert tuples/numpy scalars to YAML-safe builtins."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalar
        return value.item()
    return value


def _number(raw: Any, key: str, errors: list[str], *, integer: bool = False) -> float | int | None:
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        errors.append(f"meta.yaml: {key} must be a number, got {raw!r}")
        return None
    if not math.isfinite(raw):
        errors.append(f"meta.yaml: {key} must be finite, got {raw!r}")
        return None
    if integer:
        if raw != int(raw) or raw <= 0:
            errors.append(f"meta.yaml: {key} must be a positive whole number, got {raw!r}")
            return None
        return int(raw)
    return float(raw)


def camera_from_dict(raw: Any, errors: list[str]) -> CameraModel:
    """A ``camera:`` mapping (width, height, fx, fy, cx, cy, height_m, pitch_deg, optional dist list);
    every problem is appended to ``errors`` and the key's default kept."""
    return _camera(raw, errors)


def _dist(raw: Any, errors: list[str]) -> tuple[float, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, (list, tuple)) or len(raw) not in (0, 4, 5, 8, 12, 14):
        errors.append("meta.yaml: camera.dist must be a list of 4, 5, 8, 12 or 14 OpenCV distortion coefficients")
        return ()
    values = [_number(c, "camera.dist", errors) for c in raw]
    return () if any(v is None for v in values) else tuple(float(v) for v in values)


def _camera(raw: Any, errors: list[str]) -> CameraModel:
    if raw is None:
        return CameraModel()
    if not isinstance(raw, dict):
        errors.append(f"meta.yaml: camera must be a mapping of {', '.join(_CAMERA_INT + _CAMERA_FLOAT)}")
        return CameraModel()
    values: dict[str, Any] = {}
    for key in _CAMERA_INT + _CAMERA_FLOAT:
        if key in raw:
            v = _number(raw[key], f"camera.{key}", errors, integer=key in _CAMERA_INT)
            if v is not None:
                values[key] = v
    for key in ("fx", "fy"):
        if key in values and values[key] <= 0:
            errors.append(f"meta.yaml: camera.{key} must be positive, got {values[key]}")
            values.pop(key)
    _plausible_camera(values, errors)
    dist = _dist(raw.get("dist"), errors)
    return CameraModel(**values, dist=dist)


def _out_of(errors: list[str], key: str, value: float, low: float, high: float, unit: str, why: str) -> bool:
    if low <= value <= high:
        return False
    errors.append(f"meta.yaml: {key} is {value:g}{unit}, outside the physical range {low:g}..{high:g}{unit} "
                  f"({why}); fix the value or re-import the recording")
    return True


def _plausible_camera(values: dict[str, Any], errors: list[str]) -> None:
    """Drop (with an error each) camera values outside physical ranges, so that nothing absurd is used."""
    defaults = CameraModel()
    for key in _CAMERA_INT:
        if key in values and _out_of(errors, f"camera.{key}", values[key], *IMAGE_SIDE_RANGE_PX, " px", "image size"):
            values.pop(key)
    width, height = values.get("width", defaults.width), values.get("height", defaults.height)
    for key, side in (("fx", width), ("fy", height)):
        if key in values:
            low, high = FOCAL_PER_WIDTH[0] * side, FOCAL_PER_WIDTH[1] * side
            if _out_of(errors, f"camera.{key}", values[key], low, high, " px", f"a field of view of 3-170 degrees at {side} px"):
                values.pop(key)
    for key, side in (("cx", width), ("cy", height)):
        if key in values and _out_of(errors, f"camera.{key}", values[key], -0.5, side - 0.5, " px",
                                     "the principal point lies in the image"):
            values.pop(key)
    if "height_m" in values and _out_of(errors, "camera.height_m", values["height_m"], *HEIGHT_RANGE_M, " m",
                                        "the phone's height above the floor"):
        values.pop("height_m")
    if "pitch_deg" in values and _out_of(errors, "camera.pitch_deg", values["pitch_deg"], *PITCH_RANGE_DEG, " deg",
                                         "the phone's tilt"):
        values.pop("pitch_deg")


def meta_from_dict(raw: Any) -> tuple[RecordingMeta, list[str]]:
    """Parse a loaded ``meta.yaml``; returns the meta and every fatal error found (may be empty).

    The format tag must be exactly :data:`FORMAT`; a missing or different one is an error, because
    a reader cannot know what another version means.
    """
    errors: list[str] = []
    if not isinstance(raw, dict):
        return RecordingMeta(), [f"meta.yaml: expected a mapping of keys (format, device, ...), got {type(raw).__name__}"]
    fmt = raw.get("format")
    if fmt is None:
        errors.append(f"meta.yaml: no 'format' key (expected 'format: {FORMAT}')")
    elif fmt != FORMAT:
        errors.append(f"meta.yaml: unknown format version {fmt!r}; this reader knows {FORMAT!r}")
    rate = raw.get("imu_rate_hz", 100.0)
    rate_v = _number(rate, "imu_rate_hz", errors)
    if rate_v is not None and rate_v <= 0:
        errors.append(f"meta.yaml: imu_rate_hz must be positive, got {rate_v}")
        rate_v = None
    if rate_v is not None and _out_of(errors, "imu_rate_hz", rate_v, *IMU_RATE_RANGE_HZ, " Hz", "a phone's IMU rate"):
        rate_v = None
    route = raw.get("route") or ()
    if not isinstance(route, (list, tuple)):
        errors.append("meta.yaml: route must be a list of node ids")
        route = ()
    extra = raw.get("extra") or {}
    if not isinstance(extra, dict):
        errors.append("meta.yaml: extra must be a mapping")
        extra = {}
    extra = dict(extra)
    for key, value in raw.items():
        if key not in _KNOWN:
            extra[str(key)] = value
    meta = RecordingMeta(
        format=FORMAT,
        device=str(raw.get("device") or ""),
        source=str(raw.get("source") or ""),
        imu_rate_hz=rate_v if rate_v is not None else 100.0,
        camera=_camera(raw.get("camera"), errors),
        venue_id=str(raw.get("venue_id") or ""),
        route=tuple(str(r) for r in route),
        extra=extra,
    )
    return meta, errors
