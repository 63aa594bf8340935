"""One visitor's walk: the navigator (unchanged, as ``arianna navigate`` builds it) and its recording.

:meth:`Walk.feed` runs on a worker thread, one call at a time per walk: it decodes frames,
writes what it feeds to the recording (when recording), feeds the navigator and returns the
guidance events; at the end of each call it refreshes :attr:`Walk.snapshot`, the plain values
that ``state`` and ``where`` report, so the event loop never reads the navigator while it runs.

A recording holds exactly the items fed, with the values the navigator saw (times at 1 us, IMU
values at 7 significant digits, frames lossless), and each destination change in ``controls.csv``
at its place in that stream, so ``arianna navigate`` replays it to the same events.

A venue with levels is walked by :class:`runtime.nav.floors.LevelNavigator` (what ``arianna
navigate --needs`` runs): the route for the visitor's profile, the connector's guidance, the level
changed only on evidence (a marker, or the phone's barometer: ``pressure`` messages, written to
the recording's ``pressure.csv``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from runtime.camera import CameraModel
from runtime.nav.navigator import Navigator
from runtime.nav.session import start_from_place
from runtime.recording import RecordingMeta, RecordingWriter
from runtime.serve.timing import PendingFrame
from runtime.serve.venues import ServedVenue
from runtime.values import FrameSample, GuidanceEvent, ImuSample, PressureSample
from runtime.venue.i18n import text_in

__all__ = ["Walk", "Fed", "round7"]

MAX_PRESSURE_KEPT = 200_000  # [readings] written to a recording at most (a day at 2 Hz; ~6 MB)


def round7(value: float) -> float:
    """``value`` at the 7 significant digits a recording stores."""
    return float(f"{value:.7g}")


@dataclass
class Fed:
    """What one :meth:`Walk.feed` call did."""

    events: list[GuidanceEvent]
    frame_arrivals_s: list[float]  # server monotonic arrival time of each frame fed
    frames_bad: int = 0


class Walk:
    """Navigator + optional recording for one session's walk.

    Attributes:
        nav: the navigator; destination: the POI id; start: the start place id (None: unknown).
        snapshot: the latest plain state (see :meth:`_snap`).
    """

    def __init__(self, served: ServedVenue, destination: str, start: str | None, camera: CameraModel,
                 record_to: Path | None = None, device: str = "", extra: dict | None = None,
                 language: str | None = None, profile: str = "shortest") -> None:
        self.served = served
        poi = served.poi(destination)
        if poi is None:
            raise ValueError(f"no destination {destination!r}")
        self.destination = poi.id
        self.start = start
        self.camera = camera
        self.language = language or served.language  # the session's: what the visitor hears
        self.levels = bool(served.venue.levels)
        self.profile = profile
        if self.levels:  # as `arianna navigate --needs` walks it (raises NoRoute when the profile cannot)
            from runtime.nav.floors import LevelNavigator
            from runtime.nav.navigator import TRACK_KEEP_RECORDS

            self.nav = LevelNavigator(served.venue, start, poi.id, camera, profile=profile, guidance=served.guidance,
                                      keep_track=TRACK_KEEP_RECORDS, language=self.language)
        else:
            start_pose = start_from_place(served.graph, start, poi.id) if start else None
            self.nav = Navigator.create(served.venue, served.graph, poi.id, camera, start=start_pose,
                                        guidance=served.guidance, language=self.language)
        self.pressure: list[PressureSample] = []  # what was fed, for the recording's pressure.csv
        self.pressure_fed = 0
        self.frames_fed = 0
        self.imu_fed = 0
        self.frames_bad = 0
        self._imu_t: list[float] = []
        self._last_fed: tuple[float | None, str] = (None, "start")  # the last item fed: (t_s, stream)
        self.cpu_s = {"decode": 0.0, "navigator": 0.0, "record": 0.0}  # [s] thread CPU time of each part
        self.writer: RecordingWriter | None = None
        if record_to is not None:
            route = (start, poi.id) if start else ()
            meta = RecordingMeta(device=device, source="arianna-serve", camera=camera, venue_id=served.id,
                                 route=route, extra={"live": {**dict(extra or {}), "language": self.language,
                                                              **({"profile": profile} if self.levels else {})}})
            self.writer = RecordingWriter(record_to, meta)
        self.snapshot: dict[str, Any] = self._snap()

    # ------------------------------------------------------------------ feeding (worker thread)

    def feed(self, items: list[ImuSample | PendingFrame]) -> Fed:
        """Feed items in order; the events due and the arrival time of each frame fed.

        Thread CPU time is read around the whole call and around each decode and recording write
        (not around each IMU sample: a clock read costs a few microseconds in a VM, as much as a
        sample's PDR); the navigator's share is the rest.
        """
        events: list[GuidanceEvent] = []
        arrivals: list[float] = []
        bad = 0
        cpu = self.cpu_s
        clock = time.thread_time
        writer = self.writer
        feed = self.nav.feed
        start = clock()
        decode_s = record_s = 0.0
        last = None
        for item in items:
            if type(item) is PendingFrame:
                t0 = clock()
                image = _decode(item.data)
                decode_s += clock() - t0
                if image is None or image.shape[1] != self.camera.width or image.shape[0] != self.camera.height:
                    bad += 1
                    continue
                sample = FrameSample(item.t_s, self.frames_fed, image)
                if writer is not None:
                    t0 = clock()
                    writer.add_frame(item.t_s, image)
                    record_s += clock() - t0
                self.frames_fed += 1
                arrivals.append(item.arrived_s)
            elif type(item) is PressureSample:
                sample = item
                self.pressure_fed += 1
                if writer is not None and len(self.pressure) < MAX_PRESSURE_KEPT:
                    self.pressure.append(item)
                if not self.levels:  # (a one-floor walk has no use for it; the one-floor navigator takes none)
                    last = item
                    continue
            else:
                sample = item
                if writer is not None:
                    t0 = clock()
                    writer.add_imu(sample)
                    record_s += clock() - t0
                if len(self._imu_t) < 2000:
                    self._imu_t.append(sample.t_s)
                self.imu_fed += 1
            out = feed(sample)
            last = item
            if out:
                events.extend(out)
        if last is not None and type(last) is not PressureSample:  # where a control given now happens (controls.csv)
            self._last_fed = (last.t_s, "frame" if type(last) is PendingFrame else "imu")
        self.frames_bad += bad
        if self.levels and events:  # the distance left is to the destination, not to the connector's door
            after = self.nav.tape_after_m
            events = [replace(e, residual_m=e.residual_m + after) if math.isfinite(e.residual_m) else e for e in events]
        self.snapshot = self._snap()
        total = clock() - start
        cpu["decode"] += decode_s
        cpu["record"] += record_s
        cpu["navigator"] += max(total - decode_s - record_s, 0.0)
        return Fed(events, arrivals, bad)

    def repeat(self, t_s: float) -> GuidanceEvent | None:
        """The last spoken instruction again (kind ``repeat``)."""
        return self.nav.repeat_last(t_s)

    def change_destination(self, ref: str, profile: str | None = None) -> str:
        """Guide to another POI from where the visitor is (:meth:`Navigator.change_destination`; across
        levels with ``profile``, the visitor's needs). Returns "" when done, else the sentence that
        says why no route meets the needs (the walk goes on as before then)."""
        poi = self.served.poi(ref)
        if poi is None:
            raise ValueError(f"no destination {ref!r}")
        new_profile = None
        if self.levels:
            problem = self.nav.change_destination(poi.id, profile or self.profile)
            if problem:
                return problem
            if (profile or self.profile) != self.profile:
                new_profile = self.profile = profile
        if self.writer is not None:  # replayed by arianna navigate at the same place in the stream
            from runtime.recording.controls import RecordedControl

            if new_profile is not None:  # (the needs first, then the destination they go with)
                self.writer.add_control(RecordedControl(*self._last_fed, "profile", new_profile))
            self.writer.add_control(RecordedControl(*self._last_fed, "destination", poi.id))
        if not self.levels:
            self.nav.change_destination(poi.id)
        self.destination = poi.id
        self.snapshot = self._snap()
        return ""

    # ------------------------------------------------------------------ state

    def _snap(self) -> dict[str, Any]:
        if self.levels:
            return self._snap_levels()
        return {**self._snap_of(self.nav), "destination": self.destination, "arrived": bool(self.nav.engine.arrived),
                "frames_fed": self.frames_fed, "cpu_s": dict(self.cpu_s)}

    def _snap_levels(self) -> dict[str, Any]:
        """The state of a walk across levels: the floor leg's (None while the floor is not known)
        with the tape after it in the distance left, and the level confirmed ("" while not)."""
        levels = self.nav
        leg = levels.current
        level = levels.level
        lv = self.served.venue.level(level) if level else None
        name = text_in(lv, "name", self.language, self.served.venue.language) if lv is not None else None
        out = {"level": level or None, "level_name": name,  # (in the session's language)
               "destination": self.destination, "arrived": bool(levels.arrived), "frames_fed": self.frames_fed,
               "cpu_s": dict(self.cpu_s), "profile": self.profile}
        if leg is None:
            return {"t_s": _f(levels._last_t) if levels.events or self.imu_fed else None, "position_known": False,
                    "tape_visible": None, "sigma_m": None, "edge": None, "offset_m": None, "distance_left_m": None,
                    "tape": None, "next_junction": None, **out}
        snap = self._snap_of(leg)
        left = snap["distance_left_m"]
        snap["distance_left_m"] = _f(left + levels.tape_after_m) if left is not None else None
        return {**snap, **out}

    def _snap_of(self, nav: Navigator) -> dict[str, Any]:
        rec = nav.track[-1] if nav.track else None
        vision = getattr(nav.pipeline, "last_vision", None)
        tape = getattr(vision, "tape", None)
        tape_d = None
        if tape is not None and tape.visible:
            tape_d = {"angle_rad": _f(tape.angle_rad), "offset_m": _f(tape.offset_m), "confidence": _f(tape.confidence)}
        match = rec.match if rec is not None else None
        return {"t_s": _f(rec.pose.t_s) if rec is not None else None, "position_known": match is not None,
                "tape_visible": bool(rec.tape_visible) if rec is not None else None,
                "sigma_m": _f(rec.pose.pos_sigma_m) if rec is not None else None,
                "edge": match.edge_id if match is not None else None,
                "offset_m": _f(match.offset_m) if match is not None else None,
                "distance_left_m": _f(nav.engine.residual_m), "tape": tape_d, "next_junction": self._next_junction(nav)}

    @staticmethod
    def _next_junction(nav: Navigator) -> str | None:
        """The id of the next prompted turn's node (data for the page, never spoken), None past the last."""
        engine = nav.engine
        if engine.tracker is None or engine.prompter is None:
            return None
        along = engine.tracker.along_m
        ahead = [t for t in engine.prompter.turns if t.turn.at_m > along]
        return ahead[0].turn.node_id if ahead else None

    def where_text(self) -> str:
        """What ``where`` says (worded by the guidance: :meth:`Navigator.where_text`)."""
        return self.nav.where_text()

    # ------------------------------------------------------------------ end

    def imu_rate_hz(self) -> float:
        """The IMU rate of the walk's first samples (median interval), 100 when unknown."""
        if len(self._imu_t) < 3:
            return 100.0
        dt = float(np.median(np.diff(self._imu_t)))
        return round(1.0 / dt, 3) if dt > 0 else 100.0

    def close(self, extra: dict | None = None) -> Path | None:
        """Finish the recording (atomically moved into place); its path, or None when not recording."""
        if self.writer is None:
            return None
        writer, self.writer = self.writer, None
        if self.pressure:  # the barometer as fed: `arianna navigate` merges it in the same order
            from runtime.recording.pressure import PRESSURE_FILE, pressure_csv

            writer.write_text(PRESSURE_FILE, pressure_csv(self.pressure))
        live = {**writer.meta.extra.get("live", {}), **(extra or {})}
        writer.meta = replace(writer.meta, imu_rate_hz=self.imu_rate_hz(), extra={**writer.meta.extra, "live": live})
        if writer.n_imu == 0:  # the reader refuses a recording without an IMU sample
            writer.abort()
            return None
        return writer.close()

    def abort(self) -> None:
        """Drop the recording being written."""
        if self.writer is not None:
            self.writer.abort()
            self.writer = None


def _decode(data: bytes) -> np.ndarray | None:
    import cv2

    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    return image if image is not None and image.size else None


def _f(value: float | None, digits: int = 3) -> float | None:
    return round(float(value), digits) if value is not None and math.isfinite(value) else None
