"""The venue model: load, validate, query and save ``venues/<id>/venue.yaml``.

Modules:

* ``runtime.venue.model``: the frozen value types (:class:`Venue`, :class:`Node`, ...).
* ``runtime.venue.loader``: ``read_venue(path) -> (Venue | None, list[Problem])`` parses and checks
  structure; ``load_venue(path) -> Venue`` reads and validates, raising
  :class:`runtime.errors.VenueError` (with every problem) when there is any error;
  ``check_venue(path) -> (Venue | None, list[Problem])`` reads and validates without raising.
  ``path`` is a venue folder or its ``venue.yaml``. ``parse_venue(text, file)`` does the same for
  text in memory. (:mod:`runtime.venue.yamlsrc` and :mod:`runtime.venue.fields` are its parts.)
* ``runtime.venue.validate``: ``validate_venue(venue) -> list[Problem]`` (errors and warnings;
  geometric rules in :mod:`runtime.venue.checks_geometry`).
* ``runtime.venue.geometry``: plain polyline helpers (``edge_points``, ``point_at``, ``poi_point``).
* ``runtime.venue.writer``: ``venue_to_dict(venue) -> dict`` and ``save_venue(venue, path)``
  (atomic, keeps ``venue.yaml.bak``, stable key order, round-trips).
* ``runtime.venue.graph``: :class:`VenueGraph` (geometry, nearest tape, routes, turns).
"""
