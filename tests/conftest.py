"""Shared hypothesis profile, strategies and brute-force references for the smest test suite.

Depth of the property tests
---------------------------
Every property runs ``SMEST_HYPOTHESIS_EXAMPLES`` examples (default 300, which keeps the whole
suite at about a minute on two cores). The deep run is ``SMEST_HYPOTHESIS_EXAMPLES=1000000``
(hours; run it before a release or after touching a kernel). The filter properties, where one
example is a whole 200-1000-step run, use ``filter_examples()`` = a third of that number.

Brute-force references
----------------------
The soundness checks never use a looser tolerance than the sets' own ``.contains`` (a few ulps).
Reference points (vertices of Minkowski sums, vertices of intersections) are computed in extended
precision (``numpy.longdouble``) and rounded once to float64, so they are within half an ulp of
the exact point; the library's outward rounding plus ``contains``' few-ulp tolerance must cover
that. Tightness checks (the result is *not larger* than the exact set) compare with a relative
tolerance, stated at each use, because the library rounds outward on purpose.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import smest

# --------------------------------------------------------------------------------------------
# hypothesis profile
# --------------------------------------------------------------------------------------------

EXAMPLES = int(os.environ.get("SMEST_HYPOTHESIS_EXAMPLES") or 300)

settings.register_profile(
    "smest",
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.filter_too_much,
        HealthCheck.data_too_large,
    ],
    print_blob=True,
)
settings.load_profile("smest")


def examples(at_default: int) -> int:
    """A property's example count: ``at_default`` at the default depth, scaled with
    ``SMEST_HYPOTHESIS_EXAMPLES`` (so a deep run deepens every property)."""
    return max(1, round(at_default * EXAMPLES / 300))


def filter_examples() -> int:
    """Examples for the properties whose single example is a long filter run."""
    return max(5, EXAMPLES // 3)


# --------------------------------------------------------------------------------------------
# scalar / array strategies
# --------------------------------------------------------------------------------------------

#: Moderate magnitudes (0 or 1e-6 <= |x| <= 1e3). Extreme magnitudes have their own tests.
coords = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, allow_subnormal=False).map(
    lambda x: 0.0 if abs(x) < 1e-6 else x
)
#: Non-negative widths, zero included.
widths = st.floats(0.0, 1e2, allow_nan=False, allow_infinity=False, allow_subnormal=False).map(
    lambda x: 0.0 if x < 1e-6 else x
)
#: Strictly positive widths.
pos_widths = st.floats(1e-3, 1e2, allow_nan=False, allow_infinity=False)
#: Unit-ish entries of matrices.
entries = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False, allow_subnormal=False).map(
    lambda x: 0.0 if abs(x) < 1e-6 else x
)


def vectors(n: int, elements: st.SearchStrategy[float] = coords) -> st.SearchStrategy[np.ndarray]:
    return hnp.arrays(np.float64, (n,), elements=elements)


def matrices(
    rows: int, cols: int, elements: st.SearchStrategy[float] = entries
) -> st.SearchStrategy[np.ndarray]:
    """Hypothesis-drawn matrices (structured: zeros, repeated values) or seeded Gaussian ones."""
    drawn = hnp.arrays(np.float64, (rows, cols), elements=elements)
    seeded = st.tuples(st.integers(0, 2**32 - 1), st.sampled_from([1e-2, 1.0, 10.0])).map(
        lambda t: np.random.default_rng(t[0]).normal(size=(rows, cols)) * t[1]
    )
    return st.one_of(drawn, seeded)


def well_conditioned(n: int, max_cond: float = 1e6) -> st.SearchStrategy[np.ndarray]:
    """Nonsingular square matrices with condition number <= max_cond."""
    return matrices(n, n).filter(lambda t: bool(np.linalg.cond(t) <= max_cond))


def unit_box_point(n: int) -> st.SearchStrategy[np.ndarray]:
    """Coordinates a with |a|_inf <= 1, often at the vertices (the hardest case)."""
    return hnp.arrays(
        np.float64,
        (n,),
        elements=st.one_of(
            st.sampled_from([-1.0, 1.0, 0.0]),
            st.floats(-1.0, 1.0, allow_subnormal=False).map(lambda x: 0.0 if abs(x) < 1e-6 else x),
        ),
    )


@st.composite
def boxes(draw, n: int | None = None, max_dim: int = 5) -> smest.Box:
    if n is None:
        n = draw(st.integers(1, max_dim))
    return smest.Box.from_center(draw(vectors(n)), draw(vectors(n, widths)))


@st.composite
def parallelotopes(
    draw, n: int | None = None, max_dim: int = 4, degenerate: bool = False
) -> smest.Parallelotope:
    """Random parallelotopes; with ``degenerate`` the generator matrix may be singular."""
    if n is None:
        n = draw(st.integers(1, max_dim))
    c = draw(vectors(n))
    if degenerate:
        t = draw(matrices(n, n))
        kill = draw(st.lists(st.integers(0, n - 1), max_size=n))
        t[:, kill] = 0.0
    else:
        t = draw(well_conditioned(n))
    return smest.Parallelotope(c, t)


def point_in(draw, s) -> np.ndarray:
    """A point of the box or parallelotope ``s``: its centre plus its generators times
    coordinates in [-1, 1]^n (often a vertex). ``draw`` is a composite's ``draw`` or
    ``data.draw``."""
    return s.center + generator_matrix(s) @ draw(unit_box_point(s.dim))


def meeting_box(draw, b: smest.Box) -> smest.Box:
    """A second box meeting ``b``: its centre a point of ``b``, random half-widths (zero
    allowed)."""
    return smest.Box.from_center(point_in(draw, b), draw(vectors(b.dim, widths)))


# --------------------------------------------------------------------------------------------
# brute-force references (extended precision, rounded once)
# --------------------------------------------------------------------------------------------

LD = np.longdouble


def sign_matrix(m: int) -> np.ndarray:
    """All 2^m sign vectors, shape (2^m, m)."""
    if m == 0:
        return np.zeros((1, 0))
    return np.array(list(itertools.product((-1.0, 1.0), repeat=m)))


def zonotope_points(centers: Sequence[np.ndarray], gens: Sequence[np.ndarray]) -> np.ndarray:
    """All points sum(centers) + [G_1 .. G_k] s, s in {-1, 1}^m: the vertices (and more) of the
    Minkowski sum of the zonotopes (c_i, G_i), in extended precision, rounded once."""
    c = np.sum([np.asarray(x, dtype=LD) for x in centers], axis=0)
    n = c.shape[0]
    cols = [np.asarray(g, dtype=LD).reshape(n, -1) for g in gens]
    g = np.hstack(cols) if cols else np.zeros((n, 0), dtype=LD)
    s = sign_matrix(g.shape[1]).astype(LD)
    return (c[None, :] + s @ g.T).astype(np.float64)


def coords_box_strip_vertices(g: np.ndarray, delta: float, hw: float) -> np.ndarray:
    """Vertices of { a in [-1, 1]^n : |g . a + delta| <= hw } (exact vertex enumeration:
    box corners inside the strip, and box edges cut by the two bounding hyperplanes)."""
    g = np.asarray(g, dtype=LD)
    n = g.shape[0]
    delta, hw = LD(delta), LD(hw)
    corners = sign_matrix(n).astype(LD)
    val = corners @ g + delta
    out = [corners[np.abs(val) <= hw]]
    others = sign_matrix(n - 1).astype(LD)
    for j in range(n):
        if g[j] == 0:
            continue
        gj = np.delete(g, j)
        for target in (hw, -hw):
            aj = (target - delta - others @ gj) / g[j]
            ok = np.abs(aj) <= 1
            pts = np.insert(others[ok], j, aj[ok], axis=1)
            out.append(pts)
    return np.vstack(out)


def box_strip_vertices(box: smest.Box, strip: smest.Strip) -> np.ndarray:
    """Vertices of B ∩ S in x, float64 (rounded once from extended precision)."""
    c = np.asarray(box.center, dtype=LD)
    b = np.asarray(box.half_widths, dtype=LD)
    p = np.asarray(strip.normal, dtype=LD)
    g = p * b
    delta = p @ c - LD(strip.value)
    a = coords_box_strip_vertices(g, delta, strip.half_width)
    return (c[None, :] + a * b[None, :]).astype(np.float64)


def parallelotope_strip_vertices(
    par: smest.Parallelotope, strip: smest.Strip
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices of P ∩ S: (points in x (float64), their generator coordinates a (longdouble))."""
    c = np.asarray(par.center, dtype=LD)
    t = np.asarray(par.generators, dtype=LD)
    p = np.asarray(strip.normal, dtype=LD)
    g = p @ t
    delta = p @ c - LD(strip.value)
    a = coords_box_strip_vertices(g, delta, strip.half_width)
    return (c[None, :] + a @ t.T).astype(np.float64), a


def _solve_exact(m: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """Exact solution of m x = rhs (Gaussian elimination over the rationals); None if singular."""
    n = len(rhs)
    a = [row[:] + [r] for row, r in zip(m, rhs, strict=True)]
    for k in range(n):
        piv = next((i for i in range(k, n) if a[i][k] != 0), None)
        if piv is None:
            return None
        a[k], a[piv] = a[piv], a[k]
        for i in range(k + 1, n):
            f = a[i][k] / a[k][k]
            if f:
                for j in range(k, n + 1):
                    a[i][j] -= f * a[k][j]
    x = [Fraction(0)] * n
    for i in reversed(range(n)):
        x[i] = (a[i][n] - sum(a[i][j] * x[j] for j in range(i + 1, n))) / a[i][i]
    return x


def exact_intersection_vertices(p: smest.Parallelotope, qc, qt) -> np.ndarray:
    """Vertices of P ∩ Q, Q = P(qt, qc) nonsingular, in exact rational arithmetic (the float64
    data taken as exact), each coordinate correctly rounded to float64. Works in P's generator
    coordinates a: |a_i| <= 1 and |M a + d| <= 1 with M = T_Q^-1 T_P, d = T_Q^-1 (c_P - c_Q)."""
    n = p.dim
    tp = [[Fraction(float(v)) for v in row] for row in p.generators]
    cp = [Fraction(float(v)) for v in p.center]
    tq = [[Fraction(float(v)) for v in row] for row in np.asarray(qt)]
    cq = [Fraction(float(v)) for v in np.asarray(qc)]
    cols = [_solve_exact(tq, [tp[i][j] for i in range(n)]) for j in range(n)]
    d = _solve_exact(tq, [cp[i] - cq[i] for i in range(n)])
    if d is None or any(c is None for c in cols):
        raise ValueError("singular T_Q")
    rows = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]  # a_i
    rows += [[cols[j][i] for j in range(n)] for i in range(n)]  # (M a)_i
    lo = [Fraction(-1)] * n + [-1 - d[i] for i in range(n)]
    hi = [Fraction(1)] * n + [1 - d[i] for i in range(n)]
    out = set()
    for idx in itertools.combinations(range(2 * n), n):
        for side in itertools.product((0, 1), repeat=n):
            rhs = [(lo, hi)[s][i] for s, i in zip(side, idx, strict=True)]
            a = _solve_exact([rows[i] for i in idx], rhs)
            if a is None:
                continue
            vals = [sum(r[j] * a[j] for j in range(n)) for r in rows]
            if all(lo[k] <= vals[k] <= hi[k] for k in range(2 * n)):
                x = [cp[i] + sum(tp[i][j] * a[j] for j in range(n)) for i in range(n)]
                out.add(tuple(float(v) for v in x))
    return np.array(sorted(out)).reshape(-1, n)


def time_update_case(draw, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arguments of ``s.time_update(A, d, W)`` for the box or parallelotope ``s`` (A n x n, d,
    W with 0 to 3 columns) and the points A s + d + W [-1, 1]^q whose hull is the exact result:
    the vertices of the Minkowski sum (and more), in extended precision, rounded once."""
    n = s.dim
    a = draw(matrices(n, n))
    drift = draw(vectors(n))
    w = draw(matrices(n, draw(st.integers(0, 3))))
    a_ld = np.asarray(a, LD)
    c = a_ld @ np.asarray(s.center, LD)
    return a, drift, w, zonotope_points([c, drift], [a_ld @ generator_matrix(s), w])


# --------------------------------------------------------------------------------------------
# assertions
# --------------------------------------------------------------------------------------------


def assert_contains(s, points: np.ndarray, what: str = "point") -> None:
    """Every row of ``points`` is in ``s`` (by the set's own few-ulp ``contains``)."""
    points = np.atleast_2d(np.asarray(points, dtype=np.float64))
    if points.shape[0] == 0:
        return
    inside = np.asarray(s.contains(points), dtype=bool)
    if not inside.all():
        bad = points[~inside]
        raise AssertionError(
            f"{(~inside).sum()} of {len(points)} {what}s outside {s!r}; first: "
            f"{bad[0].tolist()!r}; center={np.asarray(s.center).tolist()!r}"
        )


def set_arrays(s) -> dict[str, np.ndarray]:
    """Every float array (and scalar) a set exposes."""
    out = {"center": s.center, "lower": s.lower, "upper": s.upper}
    if isinstance(s, smest.Box):
        out["half_widths"] = s.half_widths
    else:
        out["generators"] = s.generators
    out["volume"] = np.array([s.volume])
    return out


def assert_no_nan(s) -> None:
    for name, a in set_arrays(s).items():
        assert not np.isnan(a).any(), f"NaN in {name} of {s!r}"


def assert_finite(s) -> None:
    """A valid set: no NaN anywhere, finite centre / generators / bounds (volume may overflow)."""
    for name, a in set_arrays(s).items():
        assert not np.isnan(a).any(), f"NaN in {name} of {s!r}"
        if name != "volume":
            assert np.isfinite(a).all(), f"non-finite {name} of {s!r}: {a!r}"


def generator_matrix(s) -> np.ndarray:
    return np.diag(s.half_widths) if isinstance(s, smest.Box) else s.generators


def same_bits(a, b) -> bool:
    """Arrays equal bit for bit (same shape, same float64 bit patterns)."""
    a = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
    b = np.ascontiguousarray(np.asarray(b, dtype=np.float64))
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_set(x, y) -> None:
    """Two sets identical bit for bit (class, centre, widths / generators, strip form)."""
    assert type(x) is type(y)
    assert same_bits(x.center, y.center)
    if isinstance(x, smest.Box):
        assert same_bits(x.half_widths, y.half_widths)
    else:
        assert same_bits(x.generators, y.generators)
        fx, fy = x.strip_form(), y.strip_form()
        assert (fx is None) == (fy is None)
        if fx is not None:
            assert same_bits(fx[0], fy[0]) and same_bits(fx[1], fy[1])


# --------------------------------------------------------------------------------------------
# random stable systems
# --------------------------------------------------------------------------------------------


def stable_matrix(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """A random matrix with spectral radius ``radius`` (non-normal in general)."""
    a = rng.normal(size=(n, n))
    rho = max(abs(np.linalg.eigvals(a)))
    return a * (radius / rho) if rho > 0 else a


def bounded_noise(rng: np.random.Generator, eps: np.ndarray, k: int) -> np.ndarray:
    """k samples of noise with |e_i| <= eps_i: uniform, a third of the entries at +-eps_i."""
    e = rng.uniform(-1.0, 1.0, size=(k, eps.shape[0]))
    extreme = rng.random(size=e.shape) < 1.0 / 3.0
    e[extreme] = np.sign(e[extreme])
    return e * eps[None, :]


def simulate(rng, a, b, g, c, eps_w, eps_v, x0, steps, u=None):
    """Truth X (steps+1, n), inputs U (steps, p) and measurements Y (steps, m)."""
    n, p = a.shape[0], b.shape[1]
    if u is None:
        u = rng.normal(size=(steps, p))
    w = bounded_noise(rng, eps_w, steps)
    v = bounded_noise(rng, eps_v, steps)
    xs = np.empty((steps + 1, n))
    ys = np.empty((steps, c.shape[0]))
    xs[0] = x0
    for k in range(steps):
        xs[k + 1] = a @ xs[k] + b @ u[k] + g @ w[k]
        ys[k] = c @ xs[k + 1] + v[k]
    return xs, u, ys


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240613)


# --------------------------------------------------------------------------------------------
# the command line, in a subprocess
# --------------------------------------------------------------------------------------------


def run_command(
    *args: str, cwd: Path | None = None, timeout: float = 300
) -> subprocess.CompletedProcess:
    """Run the command ``args`` with headless matplotlib (``MPLBACKEND=Agg``), its output
    captured as text; a failing exit status is returned, not raised."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        list(args), capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env, check=False
    )


def run_smest(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m smest ARGS`` with the interpreter running the tests (as :func:`run_command`)."""
    return run_command(sys.executable, "-m", "smest", *args, timeout=timeout)


def run_reproduce(name: str, out: Path, runs: int = 2, jobs: int = 1, timeout: float = 300) -> dict:
    """``smest reproduce NAME --runs RUNS --out OUT --quiet --jobs JOBS``: asserts that it
    succeeded and returns the JSON it wrote (``OUT/NAME.json``)."""
    r = run_smest(
        "reproduce",
        name,
        *("--runs", str(runs), "--out", str(out), "--quiet", "--jobs", str(jobs)),
        timeout=timeout,
    )
    assert r.returncode == 0, r.stderr
    return json.loads((out / f"{name}.json").read_text())


# --------------------------------------------------------------------------------------------
# real data
# --------------------------------------------------------------------------------------------


def mrclam_data() -> Path:
    """The MRCLAM folder of the real-data tests (read in place, never copied): ``$SMEST_MRCLAM``
    if set, else ``shared/data/mrclam6`` beside the repository (CI: a clean clone with a copy of
    ``shared/`` beside it) or, in a git worktree, beside its main checkout. The tests that need
    it skip when it is not a folder."""
    env = os.environ.get("SMEST_MRCLAM")
    if env:
        return Path(env)
    root = Path(__file__).resolve().parents[1]
    beside = root.parent / "shared" / "data" / "mrclam6"
    git = root / ".git"
    if not beside.is_dir() and git.is_file():
        # A worktree's .git file names <main>/.git/worktrees/<name>.
        gitdir = Path(git.read_text().partition("gitdir:")[2].strip())
        main = gitdir.parents[2] if len(gitdir.parents) > 2 else root
        return main.parent / "shared" / "data" / "mrclam6"
    return beside


MRCLAM_HEADER = (
    "# UTIAS Multi-Robot Cooperative Localization and Mapping Dataset (test copy)\n# fmt\n"
)


def write_mrclam_files(
    root: Path,
    barcodes: dict[int, int],
    landmarks: dict[int, tuple[float, float]],
    robots: dict[int, tuple[np.ndarray, np.ndarray, list[str]]],
) -> None:
    """Write a data set in the MRCLAM format: ``barcodes`` (subject -> barcode), ``landmarks``
    (subject -> position) and per robot number its commands (t, v, omega), ground truth
    (t, x, y, theta) and measurement lines."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "Barcodes.dat").write_text(
        MRCLAM_HEADER + "".join(f"  {s} \t {b}\n" for s, b in barcodes.items())
    )
    (root / "Landmark_Groundtruth.dat").write_text(
        MRCLAM_HEADER
        + "".join(
            f"  {s} \t {x:.8f} \t {y:.8f} \t 0.0001 \t 0.0002\n" for s, (x, y) in landmarks.items()
        )
    )
    for n, (odo, gt, rows) in robots.items():
        (root / f"Robot{n}_Odometry.dat").write_text(
            MRCLAM_HEADER + "".join(f"{a:.3f} \t {b:.3f} \t {c:.3f}\n" for a, b, c in odo)
        )
        (root / f"Robot{n}_Groundtruth.dat").write_text(
            MRCLAM_HEADER
            + "".join(f"{a:.3f} \t {b:.8f} \t {c:.8f} \t {d:.8f}\n" for a, b, c, d in gt)
        )
        (root / f"Robot{n}_Measurement.dat").write_text(MRCLAM_HEADER + "".join(rows))
