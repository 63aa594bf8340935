"""The venue model: frozen, typed values built by the loader from ``venues/<id>/venue.yaml``.

Coordinates are metres in the venue frame (x right/east, y up/north). Headings and orientations
are stored as installers write them, in degrees CCW from +x; the runtime converts to radians.
Geometry (shapely lines, the networkx graph) is derived in :mod:`runtime.venue.graph`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "TAPE_COLORS",
    "NODE_KINDS",
    "LANDMARK_KINDS",
    "POI_SIDES",
    "ENVIRONMENTS",
    "ColorCalibration",
    "GeoRef",
    "TapeStyle",
    "Node",
    "EdgeMessages",
    "Edge",
    "Landmark",
    "Poi",
    "Underlay",
    "UNDERLAY_IMAGE_SUFFIXES",
    "UNDERLAY_PLAN_SUFFIXES",
    "Level",
    "Connector",
    "CONNECTOR_KINDS",
    "HANDRAIL_SIDES",
    "DOOR_SIDES",
    "Venue",
    "SECTIONS",
    "VENUE_FORMAT",
    "line_key",
    "Translations",
    "DEFAULT_LANGUAGE",
]

#: Tape colors the vision stage knows HSV ranges for.
TAPE_COLORS = ("blue", "yellow", "red", "green", "white", "orange", "magenta", "black")
NODE_KINDS = ("junction", "end", "corner")
LANDMARK_KINDS = ("aruco", "qr")
POI_SIDES = ("left", "right", "ahead")
ENVIRONMENTS = ("indoor", "outdoor")
#: ways between levels (venues/README.md "Levels and connectors")
CONNECTOR_KINDS = ("lift", "stairs", "escalator", "ramp")
#: the handrail of stairs, an escalator or a ramp, walking it from its ``from`` node
HANDRAIL_SIDES = ("left", "right", "both", "none")
#: where the lift door a rider leaves by is, for one who entered and faces into the car
DOOR_SIDES = ("behind", "ahead", "left", "right")
#: the element lists of a venue, as named in venue.yaml and in ``Venue.lines`` keys
SECTIONS = ("levels", "nodes", "edges", "connectors", "landmarks", "pois")
VENUE_FORMAT = "arianna-venue/1"
DEFAULT_LANGUAGE = "en"  # a venue that names no language speaks English
#: an element's texts in languages other than the venue's default: (field, language, text), e.g.
#: ("name", "it", "Caffè"); the default language's text is the field itself (see runtime.venue.i18n)
Translations = tuple[tuple[str, str, str], ...]


def line_key(section: str, element_id: str, occurrence: int = 0) -> str:
    """The ``Venue.lines`` key of an element: ``"nodes.n1"``; a repeated id's k-th copy gets ``"~k"``.

    Key paths below an element append ``"." + key`` (``"edges.e1.points.2"``).
    """
    return f"{section}.{element_id}" + (f"~{occurrence}" if occurrence else "")


@dataclass(frozen=True, slots=True)
class GeoRef:
    """Geo-reference of the venue origin.

    Attributes:
        lat_deg, lon_deg: WGS84 latitude/longitude of the venue origin (0, 0) [deg].
        bearing_deg: compass bearing of the venue +y axis, clockwise from true north [deg].
    """

    lat_deg: float
    lon_deg: float
    bearing_deg: float = 0.0


@dataclass(frozen=True, slots=True)
class ColorCalibration:
    """A tape colour measured at the venue (``arianna calibrate``): the name people use for it and
    the HSV boxes its pixels fall in under the venue's light.

    Attributes:
        name: one of :data:`TAPE_COLORS`.
        hsv: boxes ``(h_lo, h_hi, s_lo, s_hi, v_lo, v_hi)`` in OpenCV's 8-bit HSV (hue 0..179, a box
            with ``h_lo > h_hi`` wraps through red; saturation and value 0..255).
        source: what it was fitted from (free text, for people).
    """

    name: str
    hsv: tuple[tuple[int, int, int, int, int, int], ...]
    source: str = ""


@dataclass(frozen=True, slots=True)
class TapeStyle:
    """Tape defaults: walking an edge from->to, ``left_color`` is on the left. ``color_models`` are
    the colours calibrated at the venue (none: the vision stage's named defaults)."""

    left_color: str = "blue"
    right_color: str = "yellow"
    band_width_m: float = 0.05
    color_models: tuple[ColorCalibration, ...] = ()

    def calibration(self, name: str) -> ColorCalibration | None:
        """The venue's calibrated model of a colour name, or None."""
        return next((c for c in self.color_models if c.name == name), None)


@dataclass(frozen=True, slots=True)
class Node:
    """A junction, corner or end of the tape graph.

    ``landmark``: the id of a POI the author ties to this node; a turn here is spoken "at" its name
    when the node has no name of its own (a POI that merely lies near never names a turn).
    """

    id: str
    x_m: float
    y_m: float
    kind: str = "junction"
    name: str = ""
    landmark: str = ""
    level: str = ""
    i18n: Translations = ()


@dataclass(frozen=True, slots=True)
class EdgeMessages:
    """Spoken messages when entering an edge: ``forward`` from its from-node, ``backward`` from its to-node."""

    forward: str = ""
    backward: str = ""
    i18n: Translations = ()


@dataclass(frozen=True, slots=True)
class Edge:
    """A tape segment between two nodes, optionally bent through intermediate points.

    Attributes:
        points: intermediate (x_m, y_m) vertices between the from and to nodes.
        colors: (left, right) override of the venue's tape colors for from->to, or None.
        bidirectional: False means the tape may only be walked from->to.
        environment: "indoor" or "outdoor".
        band_width_m: this tape's band width [m] where it differs from the venue's
            ``tape.band_width_m`` (one colour band; single-colour tape: the tape), else None.
    """

    id: str
    from_node: str
    to_node: str
    points: tuple[tuple[float, float], ...] = ()
    colors: tuple[str, str] | None = None
    bidirectional: bool = True
    environment: str = "indoor"
    surface: str = ""
    messages: EdgeMessages = field(default_factory=EdgeMessages)
    band_width_m: float | None = None


@dataclass(frozen=True, slots=True)
class Landmark:
    """A floor marker at surveyed coordinates.

    Attributes:
        kind: "aruco" or "qr".
        dictionary: OpenCV ArUco dictionary name (e.g. "DICT_4X4_50"); "" for QR.
        marker_id: ArUco id; -1 for QR.
        payload: QR payload text; "" for ArUco.
        x_m, y_m: marker centre [m].
        orientation_deg: direction of the printed marker's top edge, CCW from +x [deg].
        size_m: printed side length of the marker (black border included) [m].
        text: what is spoken when it is read.
    """

    id: str
    kind: str
    x_m: float
    y_m: float
    orientation_deg: float = 90.0
    size_m: float = 0.15
    dictionary: str = ""
    marker_id: int = -1
    payload: str = ""
    text: str = ""
    level: str = ""
    i18n: Translations = ()


@dataclass(frozen=True, slots=True)
class Poi:
    """A point of interest.

    Position is either ``(x_m, y_m)`` or ``edge`` + ``offset_m`` along it from its from-node; the
    loader always fills ``x_m, y_m`` (from the edge when given that way).

    Attributes:
        side: "left" or "right" of the tape walking its nearest edge from->to (the same
            convention as the tape colors), or "ahead" (at the end of the tape, in front).
        radius_m: announce radius [m].
        destination: True when users can choose it as a destination.
        audio: optional recorded description, a path relative to the venue folder ("" for none).
    """

    id: str
    name: str
    x_m: float
    y_m: float
    description: str = ""
    edge: str = ""
    offset_m: float | None = None
    side: str = "ahead"
    radius_m: float = 4.0
    category: str = ""
    destination: bool = False
    audio: str = ""
    level: str = ""
    i18n: Translations = ()


@dataclass(frozen=True, slots=True)
class Level:
    """A floor of a venue with several (a venue without ``levels`` is one plane, as ever).

    Attributes:
        name: as spoken ("first floor"); ordinal: 0 the ground floor, 1 the one above, -1 below;
        height_m: its floor's height above the floor of ordinal 0 [m] (the barometer's evidence);
        button: the label of its lift button ("1", "G"; default the ordinal).
        i18n: its name in the venue's other languages (:mod:`runtime.venue.i18n`).
    """

    id: str
    name: str
    ordinal: int
    height_m: float = 0.0
    button: str = ""
    i18n: Translations = ()

    @property
    def button_label(self) -> str:
        """What the lift button for this level says."""
        return self.button or str(self.ordinal)


@dataclass(frozen=True, slots=True)
class Connector:
    """A way between levels: a lift, stairs, an escalator or a ramp. Tape ends at each of its nodes.

    Attributes:
        kind: one of :data:`CONNECTOR_KINDS`.
        nodes: a lift's stops (one node per level it serves); stairs, escalator, ramp: (from, to).
        name: spoken ("the lift", "the main stairs"; default from the kind).
        steps: stairs: the number of steps (0: unknown).
        handrail: stairs, escalator, ramp: the handrail side walking from->to (one of :data:`HANDRAIL_SIDES`, "" unknown).
        bidirectional: False for an escalator (it runs from->to only) and for one-way stairs.
        door: lift: the side of the door the rider leaves by (one of :data:`DOOR_SIDES`).
        call: lift: how to call it, spoken at its door ("The call button is right of the door").
        buttons: lift: where the floor buttons are, spoken inside ("Buttons on the right, in braille").
        wait_s: lift: the usual wait for the car [s] (routing cost).
        length_m: ramp, escalator, stairs: length along the way [m] (0: estimated from the heights).
        text: anything else worth saying at its start.
        i18n: ``name``, ``call``, ``buttons``, ``text`` in the venue's other languages (:mod:`runtime.venue.i18n`).
    """

    id: str
    kind: str
    nodes: tuple[str, ...]
    name: str = ""
    steps: int = 0
    handrail: str = ""
    bidirectional: bool = True
    door: str = "behind"
    call: str = ""
    buttons: str = ""
    wait_s: float = 30.0
    length_m: float = 0.0
    text: str = ""
    i18n: Translations = ()

    @property
    def spoken_name(self) -> str:
        """The name said in instructions ("the lift")."""
        return self.name or {"lift": "the lift", "stairs": "the stairs", "escalator": "the escalator",
                             "ramp": "the ramp"}.get(self.kind, self.kind)


#: file types an underlay may be: a floor-plan image (a PDF's first page; its pixels are PDF points,
#: 1/72 inch), or a GeoJSON plan (rooms, shops, walls)
UNDERLAY_IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".pdf")
UNDERLAY_PLAN_SUFFIXES = (".geojson", ".json")


@dataclass(frozen=True, slots=True)
class Underlay:
    """A floor plan the editor draws under the map for tracing (the runtime never reads the file).

    Attributes:
        file: path relative to the venue folder, a PNG/JPEG image, a PDF (its first page) or a GeoJSON plan.
        px_per_m: image pixels per metre (a PDF's pixels are points: a 1:100 plan is 28.35 px/m;
            images only; None for a GeoJSON plan, which is placed
            by its own coordinates through the venue's ``geo``, or as local metres).
        top_left: venue point [m] of the image's top-left corner.
        rotation_deg: rotation of the image, CCW from the venue +x axis [deg] (0: the image's
            rows run along +x, its columns down -y).
    """

    file: str
    px_per_m: float | None = None
    top_left: tuple[float, float] = (0.0, 0.0)
    rotation_deg: float = 0.0

    @property
    def kind(self) -> str:
        """"image", "geojson", or "" for a file type the editor cannot draw."""
        suffix = "." + self.file.rsplit(".", 1)[-1].lower() if "." in self.file else ""
        return "image" if suffix in UNDERLAY_IMAGE_SUFFIXES else "geojson" if suffix in UNDERLAY_PLAN_SUFFIXES else ""


@dataclass(frozen=True, slots=True)
class Venue:
    """A whole venue. ``lines`` maps element ids (and key paths) to their YAML line numbers.

    ``language``: the language of the venue's plain texts and the one spoken by default;
    ``languages``: the languages the venue is spoken in (the default first), each element's texts
    in the others are in its ``i18n``.
    """

    id: str
    name: str
    description: str = ""
    geo: GeoRef | None = None
    tape: TapeStyle = field(default_factory=TapeStyle)
    nodes: tuple[Node, ...] = ()
    edges: tuple[Edge, ...] = ()
    landmarks: tuple[Landmark, ...] = ()
    pois: tuple[Poi, ...] = ()
    underlays: tuple[Underlay, ...] = ()
    levels: tuple[Level, ...] = ()
    connectors: tuple[Connector, ...] = ()
    language: str = DEFAULT_LANGUAGE
    languages: tuple[str, ...] = ()
    i18n: Translations = ()
    source: str = field(default="", compare=False)
    lines: dict[str, int] = field(default_factory=dict, compare=False, hash=False)
    #: section -> id -> the first element with that id; filled on first lookup (the venue is frozen)
    _by_id: dict[str, dict[str, object]] = field(default_factory=dict, init=False, repr=False, compare=False,
                                                 hash=False)

    # small lookups used everywhere, by dict (a scan per lookup made routes on big venues quadratic);
    # the graph module holds the geometry
    def _find(self, section: str, element_id: str):
        index = self._by_id.get(section)
        if index is None:
            index = {}
            for el in getattr(self, section):
                index.setdefault(el.id, el)  # the first of a repeated id, as a scan finds
            self._by_id[section] = index
        return index[element_id]

    def node(self, node_id: str) -> Node:
        """The node with this id (KeyError if absent)."""
        return self._find("nodes", node_id)

    def edge(self, edge_id: str) -> Edge:
        """The edge with this id (KeyError if absent)."""
        return self._find("edges", edge_id)

    def landmark(self, landmark_id: str) -> Landmark:
        """The landmark with this id (KeyError if absent)."""
        return self._find("landmarks", landmark_id)

    def poi(self, poi_id: str) -> Poi:
        """The POI with this id (KeyError if absent)."""
        return self._find("pois", poi_id)

    def level(self, level_id: str) -> Level:
        """The level with this id (KeyError if absent)."""
        return self._find("levels", level_id)

    def connector(self, connector_id: str) -> Connector:
        """The connector with this id (KeyError if absent)."""
        return self._find("connectors", connector_id)

    @property
    def multi_level(self) -> bool:
        """True when the venue declares ``levels``."""
        return bool(self.levels)

    def edge_colors(self, edge: Edge) -> tuple[str, str]:
        """(left, right) colors walking ``edge`` from->to."""
        return edge.colors or (self.tape.left_color, self.tape.right_color)

    def edge_band_width(self, edge: Edge) -> float:
        """The band width [m] of ``edge``'s tape: its own, else the venue's ``tape.band_width_m``."""
        return self.tape.band_width_m if edge.band_width_m is None else edge.band_width_m

    @property
    def spoken_languages(self) -> tuple[str, ...]:
        """The venue's languages, the default first (just the default when none are declared)."""
        return (self.language, *(x for x in self.languages if x != self.language))

    @property
    def destinations(self) -> tuple[Poi, ...]:
        """POIs users can choose as destinations."""
        return tuple(p for p in self.pois if p.destination)
