"""Reproducible experiments of SPEC section 8: ``smest reproduce E1`` ... ``E9``.

Each experiment is a module ``e<k>.py`` in this package holding one function decorated with
:func:`experiment`. The runner (:mod:`._runner`) gives it a :class:`Context` (seed, size, output
folder, progress bar, process pool) and writes what it returns: ``DIR/E<k>.json`` (the
machine-readable result, keys documented per experiment and kept stable), one CSV per table and
the PNG figures the experiment draws.
"""

from __future__ import annotations

from ._runner import EXPERIMENTS, Context, Result, experiment, load_experiments, run_experiment

__all__ = [
    "EXPERIMENTS",
    "Context",
    "Result",
    "experiment",
    "load_experiments",
    "run_experiment",
]
