"""Recordings: the folder format (``meta.yaml``, ``imu.csv``, frames, ``truth.csv``, a live walk's ``controls.csv``), its reader and writer.

* :func:`open_recording` checks a folder and returns a :class:`Recording` with lazy, time-ordered
  streams (:meth:`Recording.imu`, :meth:`Recording.frames`, :meth:`Recording.stream`);
* :class:`RecordingWriter` writes one atomically (staging folder, rename on a clean close);
* :mod:`runtime.recording.importers` turns Sensor Logger, phyphox and generic CSV exports into one;
* :func:`read_pressure`: the optional barometer stream ``pressure.csv`` (``t_s,hpa``; issue 22),
  which the guidance across levels uses as evidence of the floor.

The format is specified in ``../shared/DESIGN.md`` and :mod:`runtime.recording.meta`; ``pressure.csv``
(an addition: a recording without it is as before) in :mod:`runtime.recording.pressure`.
"""

from runtime.recording.controls import RecordedControl, read_controls
from runtime.recording.extra import read_extra
from runtime.recording.meta import FORMAT, RecordingMeta
from runtime.recording.pressure import read_pressure
from runtime.recording.reader import Recording, open_recording
from runtime.recording.writer import RecordingWriter

__all__ = ["FORMAT", "RecordingMeta", "Recording", "open_recording", "RecordingWriter", "read_extra", "RecordedControl",
           "read_controls", "read_pressure"]
