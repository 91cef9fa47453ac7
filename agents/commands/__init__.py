"""One module per ``lorentz-gym`` verb (see :mod:`agents.cli`)."""
