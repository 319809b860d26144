"""``python -m smest``: the command line (see :mod:`smest.cli`)."""

from .cli import main

raise SystemExit(main())
