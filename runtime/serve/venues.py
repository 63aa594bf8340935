"""The venues a server serves (loaded once, read-only, shared by every session) and the camera of a hello.

A client names a venue by id only; the set is fixed when the server starts, so no message can
reach a file path or a venue outside it.
"""

from __future__ import annotations

import functools
import logging
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from runtime.camera import DEFAULT_CAMERA, CameraModel
from runtime.errors import UsageError
from runtime.guidance.config import GuidanceConfig, venue_guidance_config
from runtime.guidance.engine import find_poi
from runtime.guidance.i18n import base_language, supported
from runtime.serve.protocol import CameraSpec
from runtime.venue.graph import VenueGraph
from runtime.venue.i18n import localize, text_in
from runtime.venue.loader import find_venue, load_venue
from runtime.venue.model import Poi, Venue

__all__ = ["ServedVenue", "load_served", "camera_from_spec", "DEFAULT_LANGUAGE"]

DEFAULT_LANGUAGE = "en"


@dataclass(frozen=True, eq=False)
class ServedVenue:
    """One venue as the server holds it: the model, its graph, its guidance settings."""

    venue: Venue
    graph: VenueGraph
    guidance: GuidanceConfig
    path: Path

    @property
    def id(self) -> str:
        return self.venue.id

    @property
    def language(self) -> str:
        """The venue's default language (its plain texts are in it)."""
        return str(getattr(self.venue, "language", "") or DEFAULT_LANGUAGE)

    def session_language(self, asked: str | None, default: str | None = None) -> str:
        """The language a visitor's session is spoken in: the one the visitor's page asks for (its
        ``hello.lang``, the phone's language) when the venue is spoken in it and the navigator speaks
        it, else ``default`` (``arianna serve --lang``), else the venue's own."""
        if asked:
            base = base_language(asked)
            for code in self.venue.spoken_languages:
                if base_language(code) == base and supported(code):
                    return code
        return default or self.language

    @functools.cached_property
    def router(self):
        """The router across levels (:class:`runtime.venue.levelroute.LevelRouter`; the event loop's own)."""
        from runtime.venue.levelroute import LevelRouter

        return LevelRouter(self.venue)

    def route_problem(self, start: str | None, destination: str, profile: str, lang: str | None = None) -> str:
        """The sentence a visitor hears when no route from ``start`` to ``destination`` meets the route
        needs ``profile`` (a venue with levels), "" when one does, or when it cannot be told yet
        (a one-floor venue; the start unknown: planned from the first marker read); in ``lang``
        (default: the venue's)."""
        if not self.venue.levels or not start:
            return ""
        from runtime.guidance.floors import no_route_text
        from runtime.venue.levelroute import NoRoute

        poi = self.poi(destination)
        try:
            self.router.route(start, poi.id if poi else destination, profile)
        except NoRoute as err:
            return no_route_text(self.venue, err, self.poi_name(poi.id, lang) if poi else destination, profile,
                                 lang or self.language)
        except UsageError:  # an unknown or ambiguous place: the walk's own error says it
            return ""
        return ""

    def destinations(self) -> tuple[Poi, ...]:
        """The POIs a visitor can choose (all POIs when none is marked as a destination)."""
        return tuple(self.venue.destinations or self.venue.pois)

    def poi(self, ref: str) -> Poi | None:
        """The POI of an id or name, None when there is none."""
        try:
            return find_poi(self.venue, ref)
        except UsageError:
            return None

    def poi_name(self, poi_id: str, lang: str | None = None) -> str:
        """A POI's name in ``lang`` (the venue's text in it, else its default language's)."""
        poi = self.poi(poi_id)
        if poi is None:
            return poi_id
        return text_in(poi, "name", lang or self.language, self.language)

    def has_place(self, ref: str) -> bool:
        """``ref`` is a node, POI or landmark id that a start can name."""
        try:
            self.graph.resolve(ref)
        except (UsageError, KeyError, ValueError):
            return False
        return True

    def summary(self, lang: str | None = None) -> dict[str, Any]:
        """The venue summary of ``welcome`` and ``/api/venues/<id>`` (PROTOCOL.md), its texts in
        ``lang`` (default: the venue's language) where the venue has them."""
        lang = lang or self.language
        v = localize(self.venue, lang)
        places = [{"id": n.id, "name": n.name, "kind": n.kind} for n in v.nodes if n.name]
        places += [{"id": p.id, "name": p.name, "kind": "poi"} for p in v.pois]
        destinations = {p.id for p in self.destinations()}
        out = {"id": v.id, "name": v.name, "description": v.description, "language": lang,
               "languages": list(v.spoken_languages),
               "destinations": [{"id": p.id, "name": p.name, "description": p.description}
                                for p in (v.destinations or v.pois) if p.id in destinations],
               "places": places}
        if v.levels:  # (a one-floor venue's summary stays as it was)
            from runtime.guidance.floors import profile_label
            from runtime.venue.levelroute import PROFILE_LABELS

            levels = {lv.id: lv for lv in v.levels}
            kinds = {k.kind for k in v.connectors}
            out["levels"] = [{"id": lv.id, "name": lv.name, "ordinal": lv.ordinal}
                             for lv in sorted(v.levels, key=lambda lv: lv.ordinal)]
            for d in out["destinations"]:
                d["level"] = next(p.level for p in v.pois if p.id == d["id"])
                d["level_name"] = levels[d["level"]].name
            for p in places:
                p["level"] = self.router.level_of(p["id"])
            out["destinations"].sort(key=lambda d: levels[d["level"]].ordinal)  # (stable: the venue's order per level)
            shown = {"shortest": True, "avoid-stairs": "stairs" in kinds, "avoid-escalators": "escalator" in kinds,
                     "lift-only": "lift" in kinds}  # (a need the venue has nothing for is not offered)
            out["profiles"] = [{"id": pid, "name": profile_label(pid, lang)} for pid in PROFILE_LABELS if shown.get(pid)]
        return out


def load_served(refs: list[str]) -> dict[str, ServedVenue]:
    """Load each venue (folder, venue.yaml or bundled id) once; ids must be distinct.

    Raises:
        UsageError / VenueError: a venue cannot be loaded, or two have the same id.
    """
    out: dict[str, ServedVenue] = {}
    for ref in refs:
        path = find_venue(ref)
        venue = load_venue(path)
        if venue.id in out:
            raise UsageError(f"two venues have the id {venue.id!r}", where=os.fspath(path),
                             hint="serve each venue once")
        out[venue.id] = ServedVenue(venue, VenueGraph(venue), venue_guidance_config(path), Path(path))
    return out


def camera_from_spec(spec: CameraSpec, calibrated=None, device: str = "") -> CameraModel:
    """The camera model of a ``hello.camera`` (PROTOCOL.md): the hello's intrinsics when it gives all
    four; else a calibration (``arianna serve --camera FILE``, or the phone model's own from
    ``arianna calibrate-camera --device``: lens distortion included) when it fits the frames' aspect
    ratio; else the hello's field of view; else the default field of view, square pixels.

    Args:
        calibrated: the server's ``--camera`` (a :class:`runtime.camera_file.CameraFile`) or None.
        device: ``hello.device.model``, looked up among the calibrated phone models.
    """
    w, h = spec.width, spec.height
    pose = {"height_m": DEFAULT_CAMERA.height_m if spec.height_m is None else spec.height_m,
            "pitch_deg": DEFAULT_CAMERA.pitch_deg if spec.pitch_deg is None else spec.pitch_deg}
    if spec.intrinsics is None:
        cal = calibrated if calibrated is not None else _device_camera(device)
        if cal is not None:
            try:
                model = cal.for_frames(w, h)
            except UsageError as exc:  # another aspect ratio (a rotated or cropped stream): the field of view below
                model = None
                _say_unfit(cal.source, w, h, str(exc))
            if model is not None:
                return replace(model, height_m=spec.height_m if spec.height_m is not None else model.height_m,
                               pitch_deg=spec.pitch_deg if spec.pitch_deg is not None else model.pitch_deg)
    if spec.intrinsics is not None:
        fx, fy, cx, cy = spec.intrinsics
    elif spec.fov_deg is not None:
        fx = fy = (w / 2.0) / math.tan(math.radians(spec.fov_deg) / 2.0)
        cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    else:
        fx = fy = DEFAULT_CAMERA.fx * w / DEFAULT_CAMERA.width  # the default field of view, square pixels
        cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    return CameraModel(width=w, height=h, fx=float(fx), fy=float(fy), cx=float(cx), cy=float(cy), **pose)


@functools.lru_cache(maxsize=64)
def _say_unfit(source: str, width: int, height: int, why: str) -> None:
    """Log once per calibration and frame size that it does not fit (the session uses the field of view)."""
    logging.getLogger("arianna.serve").warning("the camera calibration %s does not fit %dx%d frames (%s); "
                                               "those sessions use the page's field of view", source, width, height, why)


def _device_camera(device: str):
    """The calibration ``arianna calibrate-camera --device`` kept for a phone model, or None."""
    from runtime.camera_file import device_camera_path, read_camera_file

    if not device or not any(ch.isalnum() for ch in device):
        return None
    try:
        path = device_camera_path(device)
        return read_camera_file(path) if path.is_file() else None
    except UsageError as exc:  # an unusable file of that model: as if none (the field of view is used), said in the log
        _say_unusable(device, str(exc))
        return None


@functools.lru_cache(maxsize=64)
def _say_unusable(device: str, why: str) -> None:
    """Log once per phone model and problem that its kept calibration cannot be used."""
    logging.getLogger("arianna.serve").warning("the camera calibration kept for %r cannot be used (%s); its "
                                               "sessions use the page's field of view", device, why)
