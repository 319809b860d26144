"""``python -m smest``: the command line (see :mod:`smest.apps.cli`)."""

from .apps.cli import main

raise SystemExit(main())
