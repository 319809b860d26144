"""``smest mrclam calibrate --team``: every robot's bounds for the blind team, fitted on the
ground truth of the *other* robots (leave-one-out). READS GROUND TRUTH.

- Odometry and landmark bounds: :func:`.pose_calibration.calibrate` on the other robots (the
  single-robot fit, unchanged).
- Robot-sighting bounds: fitted as the landmark range and bearing bounds (two-sided range
  interval ``[-(a_lo + b_lo r), a_hi + b_hi r]`` at the ``(1 + q_range) / 2`` quantile of each
  side, bearing at ``q_bearing``) on the sightings among the other robots (observer and target
  both other than the robot the entry is for), against the truth of the observer and of the
  target at the team steps the sighting is assigned to (:mod:`.team_blind`). Measured on
  MRCLAM-6: the sightings are biased long (median +0.03 m, the landmarks +0.01 m), and only 94%
  of them fall within the landmark range bounds, hence a fit of their own.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets import mrclam as loader

from .pose_calibration import (
    GROUND_TRUTH_NOTE,
    RANGE_KEYS,
    Calibration,
    calibrate,
    least_mean_side_bound,
)

__all__ = ["TeamCalibration", "calibrate_team", "sighting_errors"]

SIGHT_KEYS = (*RANGE_KEYS, "bearing_rad")


@dataclass
class TeamCalibration:
    """One :class:`.pose_calibration.Calibration` per robot, and per robot the bounds of its
    robot sightings (``sightings[N]``: the keys of ``Calibration.range`` and ``bearing_rad``;
    absent: the landmark bounds are used)."""

    calibrations: dict[int, Calibration]
    sightings: dict[int, dict[str, float]] = field(default_factory=dict)
    note: str = GROUND_TRUTH_NOTE + "; each robot's bounds fitted on the other robots"

    def sighting_calibration(self, n: int) -> Calibration:
        """Robot ``n``'s calibration with its sighting bounds in place of the landmark ones."""
        c = self.calibrations[n]
        s = self.sightings.get(n)
        if s is None:
            return c
        return replace(c, range={k: s[k] for k in RANGE_KEYS}, bearing_rad=s["bearing_rad"])

    def to_dict(self) -> dict[str, Any]:
        return {
            "team": True,
            "note": self.note,
            "calibrations": {str(n): asdict(c) for n, c in self.calibrations.items()},
            "sightings": {str(n): s for n, s in self.sightings.items()},
        }

    def to_json(self, path: str | Path) -> None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def from_dict(cls, d: dict[str, Any], robots: list[int]) -> TeamCalibration:
        """A team calibration, or a single-robot one used for every robot of ``robots``."""
        if "calibrations" not in d:
            one = Calibration.from_dict(d)
            return cls({n: one for n in robots}, note=one.note + "; used for every robot")
        try:
            cals = {int(n): Calibration.from_dict(c) for n, c in d["calibrations"].items()}
            sights = {
                int(n): {k: float(s[k]) for k in SIGHT_KEYS}
                for n, s in d.get("sightings", {}).items()
            }
        except (TypeError, ValueError, KeyError, AttributeError) as e:
            raise ValueError(f"not a smest MRCLAM team calibration: {e!r}") from None
        if not all(np.isfinite(v) for s in sights.values() for v in s.values()):
            raise ValueError("team calibration: sighting bounds must be finite")
        missing = [n for n in robots if n not in cals]
        if missing:
            raise ValueError(f"the team calibration has no entry for robots {missing}")
        return cls(cals, sights, note=str(d.get("note", GROUND_TRUTH_NOTE)))

    @classmethod
    def from_json(cls, path: str | Path, robots: list[int]) -> TeamCalibration:
        return cls.from_dict(json.loads(Path(path).read_text()), robots)


def sighting_errors(ds: loader.Dataset, x: Any) -> dict[str, np.ndarray]:
    """Per robot sighting of the team inputs ``x`` (:class:`.team_blind.TeamInputs`): observer
    and target numbers, measured range, range error (measured - true), absolute bearing error,
    and whether the bounds of ``x`` hold (``inside``), the truth of both robots taken at their
    step times. READS GROUND TRUTH."""
    sel = np.flatnonzero(x.kind == 1)
    obs = np.array([x.robots[int(i)] for i in x.observers[sel]], dtype=np.int64)
    tgt = np.array([x.robots[int(i)] for i in x.targets[sel]], dtype=np.int64)
    po = np.empty((sel.size, 3))
    pt = np.empty((sel.size, 3))
    for n in set(obs.tolist()) | set(tgt.tolist()):
        for who, step, out in ((obs, x.own_step, po), (tgt, x.target_step, pt)):
            k = np.flatnonzero(who == n)
            out[k] = ds.robots[n].pose_at(x.times[n][step[sel[k]]])
    q = pt[:, :2] - po[:, :2]
    d = np.hypot(q[:, 0], q[:, 1])
    e = x.bearings[sel] - (np.arctan2(q[:, 1], q[:, 0]) - po[:, 2])
    eb = np.abs((e + np.pi) % (2 * np.pi) - np.pi)
    inside = (np.abs(x.ranges[sel] - d) <= x.eps_range[sel]) & (eb <= x.eps_bearing[sel])
    r = x.raw_range[sel]
    return {"observer": obs, "target": tgt, "range": r, "range_error": r - d,
            "bearing_error": eb, "inside": inside}  # fmt: skip


def calibrate_team(
    ds: loader.Dataset,
    robots: list[int],
    quantiles: dict[str, float] | None = None,
    sighting_quantile: float | None = 0.999,
) -> TeamCalibration:
    """Every robot's bounds fitted on the ground truth of the other robots of ``robots``
    (module documentation); the sighting bounds at ``sighting_quantile`` (range and bearing;
    default the landmark quantiles). READS GROUND TRUTH."""
    from .team_blind import prepare_team

    if len(robots) < 2:
        raise ValueError("a team calibration needs at least two robots (leave-one-out)")
    cals = {n: calibrate(ds, [o for o in robots if o != n], quantiles) for n in robots}
    team = TeamCalibration(cals)
    q = dict(cals[robots[0]].quantiles)
    if sighting_quantile is not None:
        if not 0.5 <= sighting_quantile <= 1.0:
            raise ValueError("sighting_quantile must be in [0.5, 1]")
        q["range"] = q["bearing"] = sighting_quantile
    err = sighting_errors(ds, prepare_team(ds.path, robots, team))
    side = (1.0 + q["range"]) / 2.0
    for n in robots:
        sel = (err["observer"] != n) & (err["target"] != n)
        if sel.sum() < 10:
            continue
        e, r = err["range_error"][sel], err["range"][sel]
        ua, ub = least_mean_side_bound(e, r, side)
        la, lb = least_mean_side_bound(-e, r, side)
        team.sightings[n] = {
            "lower_a": la,
            "lower_b": lb,
            "upper_a": ua,
            "upper_b": ub,
            "bearing_rad": float(np.quantile(err["bearing_error"][sel], q["bearing"])),
        }
    return team
