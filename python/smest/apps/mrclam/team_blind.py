"""``smest mrclam estimate --team``: the whole MRCLAM team, blind (no compass, no true start, no
true speed), by :class:`smest.TeamPoseSlam`.

Reads only ``Barcodes.dat`` and every robot's ``RobotN_Odometry.dat`` and
``RobotN_Measurement.dat`` (:func:`smest.datasets.mrclam.read_inputs`) and a team calibration
(``smest mrclam calibrate --team``); it never opens a ground-truth file.

Design (README, "MRCLAM with the whole team"):

- **Frame**: the first robot's own start pose (origin at its position at its first step time,
  x along its heading there), exact by definition, as the single-robot ``estimate``. Every
  other robot is unknown until a measurement links it (``TeamPoseSlam``: sighted by a known
  robot, sighting a known robot, or ranging a bounded landmark); its heading starts unknown.
- **Steps**: each robot keeps its own steps, built as in the single-robot path
  (:func:`.pose_inputs.step_grid`: measurement times within ``merge_s`` form one step, gaps
  filled every ``max_step_s``), from its landmark measurements, its robot sightings and the
  sightings of it by the others (their measurement times). The team steps are the union of
  all robots' step times; a robot that does not step at a team step keeps its set (which then
  describes it at its own last step time). No speed bound is needed: a sighting at time ``t``
  is in a step of the observer and in a step of the target, each starting at most ``merge_s``
  before ``t`` (the same merge the landmark measurements get, covered by the calibrated
  bounds), and is applied at the later of the two.
- **Bounds**: robot N's odometry bounds and the bounds of its landmark measurements come from
  its entry of the team calibration, its robot-sighting bounds from its sighting entry (by
  default both fitted on the ground truth of the other robots,
  :func:`.team_calibration.calibrate_team`); the score step reports the share of sightings
  within them.

The npz: ``team`` (True), ``robots`` (R,) robot numbers, ``frame_robot``; per robot N the keys
``rN_t``, ``rN_known`` (bool), ``rN_robot_lower``, ``rN_robot_upper`` (K_N, 2) (NaN while
unknown), ``rN_robot_area``, ``rN_heading_lower``, ``rN_heading_upper`` (K_N,), in the frame
above, after each of its steps; ``landmark_subjects`` (M,), ``landmark_lower``,
``landmark_upper`` (M, 2), ``landmark_area`` (M,) (inf when unbounded); ``outliers``,
``outliers_by_robot`` (R,), ``recoveries``, ``links`` (JSON), ``unlinked``, ``sightings``,
``team_steps``, ``seconds`` (filter time), ``calibration`` (the team calibration JSON), ``options``.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from smest.datasets.mrclam import read_inputs

from .estimate import FilterOptions
from .pose_calibration import measurement_bounds, odometry_bounds, scaled_commands
from .pose_inputs import CommandPath, step_grid
from .team_calibration import TeamCalibration

__all__ = ["TeamInputs", "prepare_team", "estimate_team"]


@dataclass
class TeamInputs:
    """The filter inputs of the team (module documentation): per robot its step times
    ``times[N]`` and the rows of its steps in the robot-step arrays ``rows[N]``; the flat log of
    :meth:`smest.TeamPoseSlam.run`; the landmark ``subjects`` (target ``R + i`` is
    ``subjects[i]``); ``kind`` (N,) 0 landmark, 1 sighting; ``raw_range`` (N,) measured."""

    robots: list[int]
    times: dict[int, np.ndarray]
    rows: dict[int, np.ndarray]
    steps: int
    robot_step: np.ndarray
    robot: np.ndarray
    odometry: np.ndarray
    bounds: np.ndarray
    meas_step: np.ndarray
    observers: np.ndarray
    targets: np.ndarray
    ranges: np.ndarray
    bearings: np.ndarray
    eps_range: np.ndarray
    eps_bearing: np.ndarray
    subjects: np.ndarray
    kind: np.ndarray
    raw_range: np.ndarray
    own_step: np.ndarray
    target_step: np.ndarray


def prepare_team(
    data: str | Path, robots: list[int], cal: TeamCalibration, steps: int | None = None
) -> TeamInputs:
    """The team's inputs (no ground truth read); only the first ``steps`` team steps if given."""
    if len(set(robots)) != len(robots) or not robots:
        raise ValueError(f"robots: expected distinct robot numbers, got {robots}")
    inp = {n: read_inputs(data, n) for n in robots}
    index = {n: i for i, n in enumerate(robots)}
    # Sightings of team robots: (observer, target, t, range, bearing).
    sights = [
        (n, int(s[1]), s[0], s[2], s[3])
        for n in robots
        for s in inp[n].sightings
        if int(s[1]) in index and int(s[1]) != n
    ]
    st_t = np.array([s[2] for s in sights], dtype=np.float64)
    grids: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for n in robots:
        c = cal.calibrations[n]
        own = inp[n].measurements[:, 0]
        ts = np.concatenate([own, st_t])
        mine = np.array([s[0] == n or s[1] == n for s in sights], dtype=bool)
        keep = np.concatenate([np.ones(own.shape[0], dtype=bool), mine])
        order = np.argsort(ts[keep], kind="stable")
        grid, step_sorted = step_grid(ts[keep][order], c.merge_s, c.max_step_s)
        step_of = np.full(ts.shape[0], -1, dtype=np.int64)
        step_of[np.flatnonzero(keep)[order]] = step_sorted
        grids[n] = (grid, step_of)
    team_t = np.unique(np.concatenate([g[0] for g in grids.values()]))
    k_all = len(team_t) if steps is None else min(len(team_t), max(1, steps))
    team_t = team_t[:k_all]
    subjects = np.unique(np.concatenate([inp[n].measurements[:, 1] for n in robots])).astype(int)
    nr = len(robots)
    # Robot steps, sorted by team step (then robot).
    rs_step: list[np.ndarray] = []
    rs_robot: list[np.ndarray] = []
    rs_odo: list[np.ndarray] = []
    rs_bnd: list[np.ndarray] = []
    times: dict[int, np.ndarray] = {}
    rows: dict[int, np.ndarray] = {}
    gidx: dict[int, np.ndarray] = {}
    for n in robots:
        c = cal.calibrations[n]
        grid = grids[n][0]
        g = np.searchsorted(team_t, grid)
        g[grid > team_t[-1]] = k_all
        gidx[n] = g
        live = g < k_all
        motion = CommandPath(scaled_commands(c, inp[n].odometry), c.delay_s).steps(grid[live])
        rs_step.append(g[live])
        rs_robot.append(np.full(int(live.sum()), index[n]))
        rs_odo.append(motion)
        rs_bnd.append(odometry_bounds(c, motion))
        times[n] = grid[live]
    step_cat = np.concatenate(rs_step)
    rs_order = np.argsort(step_cat, kind="stable")
    pos = np.empty_like(rs_order)
    pos[rs_order] = np.arange(rs_order.shape[0])
    start = 0
    for n, s in zip(robots, rs_step, strict=True):
        rows[n] = pos[start : start + s.shape[0]]
        start += s.shape[0]
    # Measurements: landmarks of each robot, then sightings.
    keys = ("step", "obs", "tgt", "r", "b", "kind", "own", "ts")
    cols: dict[str, list[Any]] = {k: [] for k in keys}
    for n in robots:
        m = inp[n].measurements
        k_own = grids[n][1][: m.shape[0]]
        cols["step"].append(gidx[n][k_own])
        cols["obs"].append(np.full(m.shape[0], index[n]))
        cols["tgt"].append(nr + np.searchsorted(subjects, m[:, 1].astype(int)))
        cols["r"].append(m[:, 2])
        cols["b"].append(m[:, 3])
        cols["kind"].append(np.zeros(m.shape[0], dtype=np.int64))
        cols["own"].append(k_own)
        cols["ts"].append(np.full(m.shape[0], -1))
    for j, (o, t, _, r, b) in enumerate(sights):
        n_own = inp[o].measurements.shape[0]
        n_t = inp[t].measurements.shape[0]
        ko, kt = grids[o][1][n_own + j], grids[t][1][n_t + j]
        cols["step"].append([max(gidx[o][ko], gidx[t][kt])])
        cols["obs"].append([index[o]])
        cols["tgt"].append([index[t]])
        cols["r"].append([r])
        cols["b"].append([b])
        cols["kind"].append([1])
        cols["own"].append([ko])
        cols["ts"].append([kt])
    cat = {k: np.concatenate([np.asarray(v) for v in vs]) for k, vs in cols.items()}
    live = cat["step"] < k_all
    order = np.argsort(cat["step"][live], kind="stable")
    cat = {k: v[live][order] for k, v in cat.items()}
    rng = np.empty(cat["r"].shape[0])
    er = np.empty_like(rng)
    eb = np.empty_like(rng)
    for i, n in enumerate(robots):
        for kind, c in ((0, cal.calibrations[n]), (1, cal.sighting_calibration(n))):
            sel = (cat["obs"] == i) & (cat["kind"] == kind)
            rng[sel], er[sel], eb[sel] = measurement_bounds(c, cat["r"][sel])
    return TeamInputs(
        robots=list(robots),
        times=times,
        rows=rows,
        steps=k_all,
        robot_step=step_cat[rs_order].astype(np.int64),
        robot=np.concatenate(rs_robot)[rs_order].astype(np.int64),
        odometry=np.concatenate(rs_odo)[rs_order],
        bounds=np.concatenate(rs_bnd)[rs_order],
        meas_step=cat["step"].astype(np.int64),
        observers=cat["obs"].astype(np.int64),
        targets=cat["tgt"].astype(np.int64),
        ranges=rng,
        bearings=cat["b"].astype(np.float64),
        eps_range=er,
        eps_bearing=eb,
        subjects=subjects,
        kind=cat["kind"].astype(np.int64),
        raw_range=cat["r"].astype(np.float64),
        own_step=cat["own"].astype(np.int64),
        target_step=cat["ts"].astype(np.int64),
    )


def estimate_team(x: TeamInputs, cal: TeamCalibration, opts: FilterOptions) -> dict[str, Any]:
    """Run :class:`smest.TeamPoseSlam` on ``x``; the npz content (module documentation)."""
    from smest import TeamPoseSlam

    # TeamPoseSlam takes no turn windows (a link moves a robot's frame, which their history
    # would not follow); recorded as off, so that the "alone" runs scored against the team
    # (team_score.score_alone, from the saved options) run without them too.
    opts = replace(opts, turn_windows=False)
    kw = asdict(opts)
    kw.pop("turn_windows")
    slam = TeamPoseSlam(len(x.robots), **kw)
    t0 = time.perf_counter()
    out = slam.run(
        x.robot_step, x.robot, x.odometry, x.bounds, x.meas_step, x.observers, x.targets,
        x.ranges, x.bearings, x.eps_range, x.eps_bearing, x.steps,
    )  # fmt: skip
    seconds = time.perf_counter() - t0
    m = len(x.subjects)
    res: dict[str, Any] = {
        "team": np.bool_(True),
        "robots": np.asarray(x.robots, dtype=np.int64),
        "frame_robot": np.int64(x.robots[0]),
        "team_steps": np.int64(x.steps),
    }
    for n in x.robots:
        r = x.rows[n]
        res[f"r{n}_t"] = x.times[n]
        res[f"r{n}_known"] = np.asarray(out["known"])[r]
        for key in ("robot_lower", "robot_upper", "robot_area", "heading_lower", "heading_upper"):
            res[f"r{n}_{key}"] = np.asarray(out[key])[r]
    pad = max(0, m - len(out["landmark_area"]))
    res["landmark_subjects"] = x.subjects
    res["landmark_lower"] = np.vstack([out["landmark_lower"], np.full((pad, 2), -np.inf)])[:m]
    res["landmark_upper"] = np.vstack([out["landmark_upper"], np.full((pad, 2), np.inf)])[:m]
    res["landmark_area"] = np.concatenate([out["landmark_area"], np.full(pad, np.inf)])[:m]
    outs = slam.outliers
    res["outliers"] = np.int64(len(outs))
    res["outliers_by_robot"] = np.bincount(
        [o["observer"] for o in outs], minlength=len(x.robots)
    ).astype(np.int64)
    res["recoveries"] = np.int64(len(slam.recoveries))
    res["links"] = np.str_(json.dumps(slam.links))
    res["unlinked"] = np.int64(slam.unlinked)
    res["sightings"] = np.int64(int(np.sum(x.kind == 1)))
    res["seconds"] = np.float64(seconds)
    res["calibration"] = np.str_(json.dumps(cal.to_dict()))
    res["options"] = np.str_(json.dumps(asdict(opts)))
    return res
