"""Authoring toolkit for installers and venue managers: the Textual TUI, marker sheets, GeoJSON.

``arianna author VENUE_DIR`` opens a venue (or starts one in an empty or missing folder). Keys
(all in the footer; ``?`` lists them): arrows move the cursor, ``space`` or a click picks what is
under it, ``[``/``]`` cycle through elements, ``+``/``-``/``f`` zoom and fit, shift+arrows pan;
``n`` node at the cursor, ``b`` ("survey") node by compass bearing (degrees clockwise from north; north is
the plan's +y without a geo-reference) and distance from the selected node, ``e`` tape between
the last two nodes picked, ``s`` split the selected tape at the cursor, ``a`` bend it through the cursor, ``l`` landmark and ``p``
POI at the cursor (snapped onto the nearest tape), ``enter`` edit, ``m`` tape messages, ``c``
swap tape colors, ``x`` delete, ``u``/``r`` undo/redo, ``ctrl+s`` save, ``v`` route preview,
``k`` marker sheets (``markers.pdf`` in the venue folder), ``i`` venue properties, ``q`` quit.

Files in the venue folder: ``venue.yaml`` (saved by the runtime's writer, previous version in
``venue.yaml.bak``), ``.autosave/venue.yaml`` (after every edit; offered for restore after a
crash), ``venue.theirs-<UTC>.yaml`` (someone else's version, kept when you save over a file that
changed on disk). The core (``model/``, ``markers``, ``geojson*``) does not import Textual.
"""
