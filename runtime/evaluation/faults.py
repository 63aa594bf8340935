"""Fault injection: transformers of a sensor stream (ImuSample | FrameSample) in time order.

Each fault is a small pure generator ``f(items, rng) -> items`` applied to the merged stream of a
recording or a simulation, so the runtime sees exactly what a misbehaving phone would deliver.
Venue-level faults (a marker surveyed at the wrong spot, an unknown marker) change the venue the
runtime is given instead of the stream; they live in :data:`VENUE_FAULTS`.

The phone held otherwise than in portrait (:func:`_turned`) is physical: the phone is turned by
``alpha = k pi/2`` about its z axis (counter-clockwise seen from the screen), so its camera sees
the floor through the same lens turned with it. The simulation renders the walker-frame
("canonical", portrait-axes) image with the camera of that holding (a fault's ``sim`` changes
the simulator's config: for landscape the camera's long side lies along the walking direction,
144 x 192 in portrait axes), and the phone delivers the sensor image (still 192 x 144) sampled
along its own axes: a device pixel offset ``d = (u - cx, v - cy)`` from the principal point sees
the canonical pixel at offset ``Rimg(alpha) d`` with ``Rimg(alpha) = [[cos a, sin a], [-sin a,
cos a]]`` (u grows towards device +x, v towards device -y; at k = 1 the device's +x is the
walking direction), i.e. ``np.rot90(canonical, -k)`` at a quarter turn. The IMU rotates with it:
``v_d = R(alpha)^T v_c`` for the accelerometer, gyroscope and magnetometer, and while the phone
turns its own rate ``d alpha / dt`` adds to the gyro's z. The runtime is given the sensor's camera
model (a fault's ``camera`` maps the simulated model to it). A turn mid-walk (``start_s``) takes
``turn_s``; the frames of the turn, whose corners the canonical render may not cover, repeat its
border there. The turning faults render a 192 x 192 canonical square (the principal point at its
centre) that holds both the portrait and the landscape sensor views; the diagonal grip a 240 x 240
one (the sensor's diagonal), which holds the view at any angle.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from runtime.camera import CameraModel
from runtime.pdr.orientation import canonical_camera
from runtime.sim.config import SimConfig
from runtime.values import FrameSample, ImuSample
from runtime.venue.model import Landmark, Venue

__all__ = ["Fault", "STREAM_FAULTS", "VENUE_FAULTS", "apply_fault"]

Item = ImuSample | FrameSample
StreamFault = Callable[[Iterable[Item], np.random.Generator], Iterator[Item]]


@dataclass(frozen=True)
class Fault:
    """A named fault: either a stream transformer or a venue transformer (or both).

    ``sim`` changes the simulator's config (the physical set-up the stream comes from) and
    ``camera`` maps the simulated camera model to the one the runtime is given (the recording's).
    """

    name: str
    description: str
    stream: StreamFault | None = None
    venue: Callable[[Venue], Venue] | None = None
    sim: Callable[[SimConfig], SimConfig] | None = None
    camera: Callable[[CameraModel], CameraModel] | None = None
    clock: tuple[float, float] | None = None  # (at_s, jump_s) of a clock jump, for scoring against truth


def _drop(kind: type, start_s: float = -math.inf, length_s: float = math.inf, fraction: float = 1.0) -> StreamFault:
    """Items of ``kind`` inside ``[start_s, start_s + length_s)`` dropped, each with ``fraction`` odds."""

    end_s = start_s + length_s if math.isfinite(start_s) else math.inf

    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        for it in items:
            if isinstance(it, kind) and start_s <= it.t_s < end_s and (
                    fraction >= 1.0 or rng.random() < fraction):
                continue
            yield it

    return f


def _replace_frames(start_s: float, length_s: float, make: Callable[[np.ndarray], np.ndarray]) -> StreamFault:
    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        for it in items:
            if isinstance(it, FrameSample) and start_s <= it.t_s < start_s + length_s:
                it = FrameSample(it.t_s, it.index, make(it.image))
            yield it

    return f


def _frozen_camera(start_s: float, length_s: float) -> StreamFault:
    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        frozen: np.ndarray | None = None
        for it in items:
            if isinstance(it, FrameSample) and start_s <= it.t_s < start_s + length_s:
                if frozen is None:
                    frozen = it.image.copy()
                it = FrameSample(it.t_s, it.index, frozen)
            yield it

    return f


def _imu_burst(start_s: float, length_s: float) -> StreamFault:
    """Samples of a stall delivered late, all at once with their original times out of order."""

    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        held: list[ImuSample] = []
        for it in items:
            if isinstance(it, ImuSample) and start_s <= it.t_s < start_s + length_s:
                held.append(it)
                continue
            if held and it.t_s >= start_s + length_s:
                yield from held
                held = []
            yield it
        yield from held

    return f


def _nan_burst(start_s: float, length_s: float) -> StreamFault:
    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        nan = math.nan
        for it in items:
            if isinstance(it, ImuSample) and start_s <= it.t_s < start_s + length_s:
                it = ImuSample(it.t_s, nan, nan, nan, nan, nan, nan)
            yield it

    return f


def _clock_jump(at_s: float, jump_s: float) -> StreamFault:
    """Every timestamp after ``at_s`` shifted by ``jump_s`` (a backwards jump if negative)."""

    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        for it in items:
            if it.t_s >= at_s:
                it = dataclasses.replace(it, t_s=it.t_s + jump_s)
            yield it

    return f


SENSOR_SIZE = (192, 144)  # [px] width, height of the phone's frames in every holding
DIAGONAL_SIDE = 240  # [px] a square render this big holds the sensor view at any angle (its diagonal)


def _clock_fault(name: str, description: str, at_s: float, jump_s: float) -> Fault:
    """A clock jump, which the fault table must also know of to score the walk against truth."""
    return Fault(name, description, _clock_jump(at_s, jump_s), clock=(at_s, jump_s))


def _device_imu(it: ImuSample, alpha_rad: float, rate_radps: float) -> ImuSample:
    """What a phone turned by ``alpha_rad`` (turning at ``rate_radps``) measures: v_d = R^T v_c."""
    c, s = math.cos(alpha_rad), math.sin(alpha_rad)
    if abs(c) < 1e-12 or abs(s) < 1e-12:  # quarter turns exactly (no 1e-17 residues)
        c, s = round(c), round(s)
    rot = lambda x, y: (c * x + s * y, -s * x + c * y)  # noqa: E731
    (ax, ay), (gx, gy), (mx, my) = rot(it.ax, it.ay), rot(it.gx, it.gy), rot(it.mx, it.my)
    return dataclasses.replace(it, ax=ax, ay=ay, gx=gx, gy=gy, gz=it.gz + rate_radps, mx=mx, my=my)


def _device_image(canonical: np.ndarray, alpha_rad: float, size: tuple[int, int]) -> np.ndarray:
    """The sensor image of ``size`` (w, h) seen from the canonical render, the phone turned by ``alpha_rad``.

    Both principal points are at the image centres (the simulated cameras' are).
    """
    w, h = size
    hc, wc = canonical.shape[:2]
    k = round(alpha_rad / (math.pi / 2))
    if abs(alpha_rad - k * math.pi / 2) < 1e-9:  # a quarter turn: a centred crop, rotated
        cw, ch = (w, h) if k % 2 == 0 else (h, w)
        x0, y0 = (wc - cw) // 2, (hc - ch) // 2
        if x0 < 0 or y0 < 0:
            raise ValueError(f"a {wc}x{hc} render cannot give a {w}x{h} sensor image turned {k * 90} deg")
        return np.ascontiguousarray(np.rot90(canonical[y0:y0 + ch, x0:x0 + cw], -k))
    import cv2

    c, s = math.cos(alpha_rad), math.sin(alpha_rad)
    m = np.array([[c, s, 0.0], [-s, c, 0.0]])  # device offset -> canonical offset
    m[:, 2] = np.array([(wc - 1) / 2, (hc - 1) / 2]) - m[:, :2] @ np.array([(w - 1) / 2, (h - 1) / 2])
    return cv2.warpAffine(canonical, m, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=cv2.BORDER_REPLICATE)


def _turned(k: float, start_s: float = -math.inf, turn_s: float = 1.0, size: tuple[int, int] | None = None,
            back_s: float = math.inf) -> StreamFault:
    """The phone turned ``k`` quarter turns from portrait: from the start, or over ``turn_s`` from ``start_s``
    (and back to portrait over ``turn_s`` from ``back_s``).

    The stream must come from a canonical render that covers the sensor view of ``size`` (w, h;
    None: the render's own size turned by k, e.g. a 144 x 192 landscape render gives 192 x 144).
    """
    full_rad = k * math.pi / 2

    def angle(t_s: float) -> tuple[float, float]:
        """(alpha [rad], d alpha / dt [rad/s]) at ``t_s``."""
        if t_s < start_s or t_s >= back_s + turn_s:
            return 0.0, 0.0
        if t_s < start_s + turn_s:
            return full_rad * (t_s - start_s) / turn_s, full_rad / turn_s
        if t_s < back_s:
            return full_rad, 0.0
        return full_rad * (1.0 - (t_s - back_s) / turn_s), -full_rad / turn_s

    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        for it in items:
            alpha_rad, rate_radps = angle(it.t_s)
            if isinstance(it, ImuSample):
                it = _device_imu(it, alpha_rad, rate_radps)
            elif isinstance(it, FrameSample):
                h, w = it.image.shape[:2]
                out_size = size or ((w, h) if k % 2 == 0 else (h, w))
                it = FrameSample(it.t_s, it.index, _device_image(it.image, alpha_rad, out_size))
            yield it

    return f


def _landscape_sim(cfg: SimConfig) -> SimConfig:
    """The walk seen by a phone in landscape, in portrait axes: the sensor's camera turned a quarter."""
    cam = canonical_camera(cfg.camera_model.scaled(*SENSOR_SIZE), 1)
    return cfg.with_(camera=cam, width=cam.width, height=cam.height)


def _square_sim(cfg: SimConfig, side: int = max(SENSOR_SIZE)) -> SimConfig:
    """A canonical square render holding the portrait and the landscape sensor view (centred).

    ``side`` of at least the sensor's diagonal (240 px) holds the view at any angle.
    """
    cam = cfg.camera_model.scaled(*SENSOR_SIZE)
    cam = dataclasses.replace(cam, width=side, height=side, cx=cam.cx + (side - cam.width) / 2,
                              cy=cam.cy + (side - cam.height) / 2)
    return cfg.with_(camera=cam, width=side, height=side)


def _sensor_camera(cam: CameraModel) -> CameraModel:
    """The phone's own 192 x 144 camera model of a canonical render (the recording's model)."""
    w, h = SENSOR_SIZE
    if (cam.width, cam.height) == (h, w):
        return canonical_camera(cam, 3)  # the landscape render back to the sensor's axes
    return dataclasses.replace(cam, width=w, height=h, cx=cam.cx - (cam.width - w) / 2, cy=cam.cy - (cam.height - h) / 2)


def _move_landmark(venue: Venue, dx_m: float, dy_m: float) -> Venue:
    """The first landmark surveyed ``(dx, dy)`` away from where it really is."""
    if not venue.landmarks:
        return venue
    first = venue.landmarks[0]
    moved = dataclasses.replace(first, x_m=first.x_m + dx_m, y_m=first.y_m + dy_m)
    return dataclasses.replace(venue, landmarks=(moved,) + venue.landmarks[1:])


def _move_first_aruco(venue: Venue, dx_m: float, dy_m: float) -> Venue:
    """The first ArUco landmark (a junction marker) surveyed ``(dx, dy)`` away from where it lies."""
    ar = next((lm for lm in venue.landmarks if lm.kind == "aruco"), None)
    if ar is None:
        return venue
    moved = dataclasses.replace(ar, x_m=ar.x_m + dx_m, y_m=ar.y_m + dy_m)
    return dataclasses.replace(venue, landmarks=tuple(moved if lm.id == ar.id else lm for lm in venue.landmarks))


def _forget_first_aruco(venue: Venue) -> Venue:
    """A junction marker on the floor that the venue file does not know: the first ArUco landmark dropped."""
    ar = next((lm for lm in venue.landmarks if lm.kind == "aruco"), None)
    return venue if ar is None else dataclasses.replace(venue, landmarks=tuple(lm for lm in venue.landmarks if lm.id != ar.id))


def _forget_landmarks(venue: Venue) -> Venue:
    """Markers on the floor the venue file does not know (unknown ids): drop them from the venue."""
    return dataclasses.replace(venue, landmarks=tuple(lm for lm in venue.landmarks[1:]))


def _swap_marker_ids(venue: Venue) -> Venue:
    """Two ArUco markers swapped on the floor (a wrong marker): their ids exchanged in the venue."""
    ar: list[Landmark] = [lm for lm in venue.landmarks if lm.kind == "aruco"]
    if len(ar) < 2:
        return venue
    a, b = ar[0], ar[1]
    swapped = {a.id: dataclasses.replace(a, marker_id=b.marker_id), b.id: dataclasses.replace(b, marker_id=a.marker_id)}
    return dataclasses.replace(venue, landmarks=tuple(swapped.get(lm.id, lm) for lm in venue.landmarks))


def _black(img: np.ndarray) -> np.ndarray:
    return np.zeros_like(img)


def _overexposed(img: np.ndarray) -> np.ndarray:
    return np.full_like(img, 255)


STREAM_FAULTS: tuple[Fault, ...] = (
    Fault("none", "no fault (reference)"),
    Fault("drop-10", "10% of frames dropped at random", _drop(FrameSample, fraction=0.10)),
    Fault("drop-50", "50% of frames dropped at random", _drop(FrameSample, fraction=0.50)),
    Fault("camera-gap-10s", "no frames for 10 s from t=20 s", _drop(FrameSample, 20.0, 10.0)),
    Fault("camera-gap-45s", "no frames for 45 s from t=15 s (PDR alone past two turns)", _drop(FrameSample, 15.0, 45.0)),
    Fault("black-5s", "black frames for 5 s from t=20 s", _replace_frames(20.0, 5.0, _black)),
    Fault("overexposed-5s", "white frames for 5 s from t=20 s", _replace_frames(20.0, 5.0, _overexposed)),
    Fault("frozen-5s", "camera frozen on one image for 5 s from t=20 s", _frozen_camera(20.0, 5.0)),
    Fault("imu-stall-1s", "no IMU samples for 1 s from t=25 s", _drop(ImuSample, 25.0, 1.0)),
    Fault("imu-burst-1s", "1 s of IMU samples delivered late, out of order", _imu_burst(25.0, 1.0)),
    Fault("imu-nan-2s", "NaN IMU samples for 2 s from t=25 s", _nan_burst(25.0, 2.0)),
    _clock_fault("clock-back-2s", "clock jumps 2 s backwards at t=25 s", 25.0, -2.0),
    _clock_fault("clock-fwd-5s", "clock jumps 5 s forwards at t=25 s", 25.0, 5.0),
    Fault("upside-down", "phone held upside down (rotated 180 deg in the screen plane)", _turned(2)),
    Fault("landscape", "phone held in landscape, its top to the left (90 deg; the camera's long side ahead)",
          _turned(1), sim=_landscape_sim, camera=_sensor_camera),
    Fault("upside-down-at-20s", "phone turned upside down during 1 s from t=20 s", _turned(2, 20.0, size=SENSOR_SIZE),
          sim=_square_sim, camera=_sensor_camera),
    Fault("landscape-at-20s", "phone turned into landscape during 1 s from t=20 s", _turned(1, 20.0, size=SENSOR_SIZE),
          sim=_square_sim, camera=_sensor_camera),
    Fault("diagonal-8s", "phone held diagonally (45 deg in the screen plane) for 8 s from t=20 s",
          _turned(0.5, 20.0, size=SENSOR_SIZE, back_s=28.0), sim=lambda cfg: _square_sim(cfg, DIAGONAL_SIDE),
          camera=_sensor_camera),
)

VENUE_FAULTS: tuple[Fault, ...] = (
    Fault("marker-moved-2m", "first landmark surveyed 2 m away from where it lies", venue=lambda v: _move_landmark(v, 2.0, 0.0)),
    Fault("marker-unknown", "a marker on the floor that the venue file does not know", venue=_forget_landmarks),
    Fault("marker-swapped", "two ArUco markers swapped on the floor", venue=_swap_marker_ids),
    Fault("aruco-moved-2m", "first ArUco (junction) marker surveyed 2 m south of where it lies",
          venue=lambda v: _move_first_aruco(v, 0.0, -2.0)),
    Fault("aruco-unknown", "first ArUco (junction) marker on the floor but not in the venue file", venue=_forget_first_aruco),
)


def apply_fault(fault: Fault, items: Iterable[Item], seed: int = 0) -> Iterator[Item]:
    """The stream with ``fault`` applied (unchanged for venue-only faults)."""
    if fault.stream is None:
        return iter(items)
    return fault.stream(items, np.random.default_rng(seed))
