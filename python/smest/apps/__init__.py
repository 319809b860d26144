"""The applications of smest, built on the library and nothing else.

- :mod:`smest.apps.cli`: the ``smest`` command line and its command table.
- :mod:`smest.apps.demo`: ``smest demo``, SM-SLAM on the simulated E6 scenario.
- :mod:`smest.apps.experiments`: ``smest reproduce E1`` ... ``E9`` (SPEC 8) and their runner.
- :mod:`smest.apps.mrclam`: ``smest mrclam``, the real MRCLAM robots alone and as a team.

An application imports the public library (``smest``, ``smest.ttc``, ``smest.fusion``,
``smest.slam``, ``smest.baselines``, ``smest.datasets``, ``smest.plot``), never ``smest._core``;
the library never imports ``smest.apps``.
"""
