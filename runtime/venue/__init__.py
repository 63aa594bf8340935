"""The venue model: load, validate, query and save ``venues/<id>/venue.yaml``.

Contract (filled in by the foundation work):

* ``runtime.venue.model``: the frozen value types (:class:`Venue`, :class:`Node`, ...).
* ``runtime.venue.loader``: ``read_venue(path) -> (Venue | None, list[Problem])`` parses and checks
  structure; ``load_venue(path) -> Venue`` reads and validates, raising
  :class:`runtime.errors.VenueError` (with every problem) when there is any error.
  ``path`` is a venue folder or its ``venue.yaml``.
* ``runtime.venue.validate``: ``validate_venue(venue) -> list[Problem]`` (errors and warnings).
* ``runtime.venue.writer``: ``venue_to_dict(venue) -> dict`` and ``save_venue(venue, path)``
  (atomic, keeps ``venue.yaml.bak``, stable key order, round-trips).
* ``runtime.venue.graph``: :class:`VenueGraph` (geometry, nearest tape, routes, turns).
"""
