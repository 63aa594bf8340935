"""One module per ``arianna`` command (see :mod:`runtime.cli`)."""
