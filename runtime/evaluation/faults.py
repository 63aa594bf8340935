"""Fault injection: transformers of a sensor stream (ImuSample | FrameSample) in time order.

Each fault is a small pure generator ``f(items, rng) -> items`` applied to the merged stream of a
recording or a simulation, so the runtime sees exactly what a misbehaving phone would deliver.
Venue-level faults (a marker surveyed at the wrong spot, an unknown marker) change the venue the
runtime is given instead of the stream; they live in :data:`VENUE_FAULTS`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from runtime.values import FrameSample, ImuSample
from runtime.venue.model import Landmark, Venue

__all__ = ["Fault", "STREAM_FAULTS", "VENUE_FAULTS", "apply_fault"]

Item = ImuSample | FrameSample
StreamFault = Callable[[Iterable[Item], np.random.Generator], Iterator[Item]]


@dataclass(frozen=True)
class Fault:
    """A named fault: either a stream transformer or a venue transformer (or both)."""

    name: str
    description: str
    stream: StreamFault | None = None
    venue: Callable[[Venue], Venue] | None = None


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


def _rotate_device(kind: str) -> StreamFault:
    """The phone turned upside down (180 deg about its z axis) or into landscape (90 deg).

    Both the IMU axes and the camera image rotate with the phone.
    """

    def f(items: Iterable[Item], rng: np.random.Generator) -> Iterator[Item]:
        for it in items:
            if isinstance(it, ImuSample):
                if kind == "upside-down":
                    it = ImuSample(it.t_s, -it.ax, -it.ay, it.az, -it.gx, -it.gy, it.gz)
                else:  # landscape: device x' = -y, y' = x (rotated 90 deg CCW about z)
                    it = ImuSample(it.t_s, it.ay, -it.ax, it.az, it.gy, -it.gx, it.gz)
            elif isinstance(it, FrameSample):
                img = np.ascontiguousarray(np.rot90(it.image, 2 if kind == "upside-down" else 1))
                if kind != "upside-down":  # keep the frame size the camera model expects
                    import cv2

                    img = cv2.resize(img, (it.image.shape[1], it.image.shape[0]), interpolation=cv2.INTER_AREA)
                it = FrameSample(it.t_s, it.index, img)
            yield it

    return f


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
    Fault("black-5s", "black frames for 5 s from t=20 s", _replace_frames(20.0, 5.0, _black)),
    Fault("overexposed-5s", "white frames for 5 s from t=20 s", _replace_frames(20.0, 5.0, _overexposed)),
    Fault("frozen-5s", "camera frozen on one image for 5 s from t=20 s", _frozen_camera(20.0, 5.0)),
    Fault("imu-stall-1s", "no IMU samples for 1 s from t=25 s", _drop(ImuSample, 25.0, 1.0)),
    Fault("imu-burst-1s", "1 s of IMU samples delivered late, out of order", _imu_burst(25.0, 1.0)),
    Fault("imu-nan-2s", "NaN IMU samples for 2 s from t=25 s", _nan_burst(25.0, 2.0)),
    Fault("clock-back-2s", "clock jumps 2 s backwards at t=25 s", _clock_jump(25.0, -2.0)),
    Fault("clock-fwd-5s", "clock jumps 5 s forwards at t=25 s", _clock_jump(25.0, 5.0)),
    Fault("upside-down", "phone held upside down (rotated 180 deg in the screen plane)", _rotate_device("upside-down")),
    Fault("landscape", "phone held in landscape (rotated 90 deg)", _rotate_device("landscape")),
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
