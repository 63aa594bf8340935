"""Importers: real phone exports and other people's data sets -> ARIANNA recordings.

* :func:`import_csv` / :func:`iter_csv_imu` / :func:`read_csv_imu`: any CSV with a column map (e.g. the Oxford
  step counter), streamed (:class:`CsvStream`);
* :func:`import_sensorlogger`: Sensor Logger exports (folder or zip, Android or iOS);
* :func:`import_phyphox`: phyphox CSV exports (folder or zip).

Every importer checks its input, writes through :class:`~runtime.recording.RecordingWriter`
(staging folder + atomic rename, so a killed import never leaves half a recording) and returns an
:class:`ImportReport`.
"""

from runtime.recording.importers.common import ImportReport, ImuArrays
from runtime.recording.importers.csv_import import (CsvStream, csv_column_ends, import_csv, iter_csv_imu, parse_column_map,
                                                    read_csv_arrays, read_csv_imu)
from runtime.recording.importers.phyphox import import_phyphox
from runtime.recording.importers.sensorlogger import import_sensorlogger

__all__ = [
    "ImportReport",
    "ImuArrays",
    "import_csv",
    "import_sensorlogger",
    "import_phyphox",
    "read_csv_imu",
    "iter_csv_imu",
    "csv_column_ends",
    "CsvStream",
    "read_csv_arrays",
    "parse_column_map",
]
