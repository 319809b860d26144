//! A certified reference for the exact feasible set of visual-angle localization (SPEC 3, SPEC 8
//! E1): the measurement set M = ∩ C_ij (intersected with a prior box) enclosed from outside and
//! from inside by a quadtree of cells decided by interval evaluation of the visual angle.
//!
//! # The cell enclosure of theta_ij
//! For a closed cell Q = [x0, x1] x [y0, y1] and a landmark l outside Q, the directions of
//! `l - p`, p in Q, form an arc of width < pi: `l - Q` is a rectangle that misses the origin, so
//! its directions lie between the two tangent rays from the origin, and those touch the
//! rectangle at corners. The arc is therefore spanned by the four corner directions. They are
//! measured relative to the direction of `l - center(Q)` (which is in the arc), by
//! `atan2(r x v, r . v)`: every relative angle is in (-pi, pi), so the ±pi cut of atan2 (the ray
//! behind l) never splits the arc — a cell straddling that ray is handled like any other.
//! With phi_i(p) in [a_i, b_i] and phi_j(p) in [a_j, b_j], theta_ij = phi_j - phi_i lies on the
//! circle in `[a_j - b_i, b_j - a_i]` (width `(b_i - a_i) + (b_j - a_j)`). When a landmark of the
//! pair lies in Q (or within a margin of it) its direction is unconstrained and so is theta_ij
//! (the whole circle): such a cell is never excluded by that pair (the landmarks are in the
//! closure of every ring, SPEC 3 "E3").
//!
//! # Rounding
//! Every enclosure is widened by [`ANGLE_PAD`] = 1e-12 rad on both sides. The computed corner
//! vectors carry a relative error of one unit roundoff, the cross/dot products γ_2, atan2 at most
//! a few ulps, the interval sums a few ulps of 4 pi, and the measured interval itself (its wrap)
//! one ulp of pi: together below 1e-13 rad, so the padded enclosure contains the exact range of
//! theta_ij over the exact cell. The landmark margin (1e-9 of the cell's size plus 1e-12 of the
//! coordinates' magnitude) keeps every arc at least ~1e-9 rad below pi, far above the rounding of
//! the relative angles.
//!
//! # Verdicts and the quadtree
//! A cell is *excluded* when some ring's feasible interval misses the padded enclosure (then no
//! point of the cell is in M), *inside* when every ring's interval contains it (then every point
//! is in M), otherwise *undecided*. [`exact_region`] starts from the prior box and splits the
//! undecided cells into four, level by level, to `depth` levels; a cell inside the box of the
//! points already proven feasible cannot change either bound and is dropped. The outer box
//! (bounding box of the undecided cells at the last level and of the proven points) contains M;
//! the inner box (bounding box of the proven-inside cells and of the cell centres proven
//! feasible, a centre being the degenerate cell) is contained in the minimum box of M. Cost:
//! O(m) atan2 per cell and O(pairs) per cell for the verdict; the number of cells per level is
//! capped by `max_cells` (the refinement then stops early, the bounds stay valid).

use nalgebra::Vector2;
use std::f64::consts::TAU;

use super::localizer::PairMeasurement;
use super::ring::{AngleInterval, Ring};
use crate::check::finite_scalar;
use crate::{Box2, Error, Result};

/// Outward padding of every cell enclosure of a visual angle (rad); see the module docs.
pub const ANGLE_PAD: f64 = 1e-12;

/// The deepest refinement accepted (2^-60 of the prior: below double precision).
pub const MAX_DEPTH: usize = 60;

/// What the rings decide about one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellVerdict {
    /// Some ring excludes every point of the cell.
    Excluded,
    /// Every ring contains every point of the cell.
    Inside,
    /// Neither could be proven.
    Undecided,
}

/// A closed axis-aligned cell `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Lower x bound.
    pub x0: f64,
    /// Upper x bound.
    pub x1: f64,
    /// Lower y bound.
    pub y0: f64,
    /// Upper y bound.
    pub y1: f64,
}

impl Cell {
    /// The cell `[lower, upper]`; errors on non-finite or reversed bounds.
    pub fn new(x0: f64, x1: f64, y0: f64, y1: f64) -> Result<Self> {
        for (v, w) in [(x0, "x0"), (x1, "x1"), (y0, "y0"), (y1, "y1")] {
            finite_scalar(v, w)?;
        }
        if x0 > x1 || y0 > y1 {
            return Err(Error::Negative {
                what: "cell upper - lower",
            });
        }
        Ok(Cell { x0, x1, y0, y1 })
    }

    /// The degenerate cell of one point.
    pub fn point(p: Vector2<f64>) -> Self {
        Cell {
            x0: p.x,
            x1: p.x,
            y0: p.y,
            y1: p.y,
        }
    }

    fn center(&self) -> Vector2<f64> {
        Vector2::new(0.5 * self.x0 + 0.5 * self.x1, 0.5 * self.y0 + 0.5 * self.y1)
    }

    /// The four quarters (their union is the cell exactly, whatever the rounding of the
    /// midpoint, as long as it lies in the cell).
    fn split(&self) -> [Cell; 4] {
        let c = self.center();
        let (xm, ym) = (c.x.clamp(self.x0, self.x1), c.y.clamp(self.y0, self.y1));
        [
            Cell {
                x1: xm,
                y1: ym,
                ..*self
            },
            Cell {
                x0: xm,
                y1: ym,
                ..*self
            },
            Cell {
                x1: xm,
                y0: ym,
                ..*self
            },
            Cell {
                x0: xm,
                y0: ym,
                ..*self
            },
        ]
    }

    fn within(&self, b: &Bounds) -> bool {
        b.x0 <= self.x0 && self.x1 <= b.x1 && b.y0 <= self.y0 && self.y1 <= b.y1
    }
}

/// The arc of directions atan2(l - p), p in `cell` (a sound enclosure, padded by
/// [`ANGLE_PAD`]): (lower, width), or `None` when `l` is in the cell or within its margin (every
/// direction possible).
pub fn direction_arc(l: &Vector2<f64>, cell: &Cell) -> Option<(f64, f64)> {
    let size = (cell.x1 - cell.x0) + (cell.y1 - cell.y0);
    let mag =
        l.x.abs()
            .max(l.y.abs())
            .max(cell.x0.abs().max(cell.x1.abs()));
    let mag = mag.max(cell.y0.abs().max(cell.y1.abs()));
    let margin = 1e-9 * size + 1e-12 * mag + f64::MIN_POSITIVE;
    if l.x >= cell.x0 - margin
        && l.x <= cell.x1 + margin
        && l.y >= cell.y0 - margin
        && l.y <= cell.y1 + margin
    {
        return None;
    }
    let r = l - cell.center();
    let base = r.y.atan2(r.x);
    let (mut lo, mut hi) = (0.0_f64, 0.0_f64);
    for (x, y) in [
        (cell.x0, cell.y0),
        (cell.x1, cell.y0),
        (cell.x0, cell.y1),
        (cell.x1, cell.y1),
    ] {
        let v = Vector2::new(l.x - x, l.y - y);
        let a = (r.x * v.y - r.y * v.x).atan2(r.dot(&v));
        lo = lo.min(a);
        hi = hi.max(a);
    }
    Some((base + lo - ANGLE_PAD, hi - lo + 2.0 * ANGLE_PAD))
}

/// A sound enclosure of the signed visual angle theta_ij(p) (SPEC 3) over `cell`, on the circle,
/// padded outward by [`ANGLE_PAD`] (see the module docs for the derivation). The whole circle
/// when a landmark lies in the cell.
pub fn visual_angle_enclosure(li: &Vector2<f64>, lj: &Vector2<f64>, cell: &Cell) -> AngleInterval {
    match (direction_arc(li, cell), direction_arc(lj, cell)) {
        (Some(ai), Some(aj)) => enclose_difference(ai, aj),
        _ => AngleInterval::FULL,
    }
}

/// The arc `phi_j - phi_i` for phi_i in `ai`, phi_j in `aj` (each (lower, width)).
fn enclose_difference(ai: (f64, f64), aj: (f64, f64)) -> AngleInterval {
    let width = ai.1 + aj.1 + 2.0 * ANGLE_PAD;
    if width >= TAU {
        return AngleInterval::FULL;
    }
    AngleInterval::from_parts(aj.0 - (ai.0 + ai.1) - ANGLE_PAD, width)
}

/// Offset of `a.lower` from `b.lower` on the circle, in [0, 2 pi).
fn offset(a: &AngleInterval, b: &AngleInterval) -> f64 {
    let s = a.lower() - b.lower();
    if s < 0.0 {
        s + TAU
    } else {
        s
    }
}

/// Whether `a` ⊂ `b` on the circle (conservative: false when in doubt).
fn arc_within(a: &AngleInterval, b: &AngleInterval) -> bool {
    if b.is_full() {
        return true;
    }
    !a.is_full() && offset(a, b) + a.width() <= b.width()
}

/// Whether `a` and `b` are disjoint on the circle (conservative: false when in doubt; the
/// enclosures are padded by [`ANGLE_PAD`], far above the rounding of this test).
fn arcs_disjoint(a: &AngleInterval, b: &AngleInterval) -> bool {
    if a.is_full() || b.is_full() {
        return false;
    }
    let s = offset(a, b);
    s > b.width() && s + a.width() < TAU
}

/// The distinct landmarks of the rings and, per ring, the indices of its two landmarks.
struct Layout {
    points: Vec<Vector2<f64>>,
    pairs: Vec<(usize, usize, AngleInterval)>,
}

impl Layout {
    fn new(rings: &[Ring]) -> Self {
        let mut points: Vec<Vector2<f64>> = Vec::new();
        let mut index = |p: Vector2<f64>| match points.iter().position(|q| *q == p) {
            Some(k) => k,
            None => {
                points.push(p);
                points.len() - 1
            }
        };
        let pairs = rings
            .iter()
            .filter(|r| !r.is_full())
            .map(|r| {
                let (li, lj) = r.landmarks();
                (index(li), index(lj), r.interval())
            })
            .collect();
        Layout { points, pairs }
    }

    fn verdict(&self, cell: &Cell, arcs: &mut Vec<Option<(f64, f64)>>) -> CellVerdict {
        arcs.clear();
        arcs.extend(self.points.iter().map(|l| direction_arc(l, cell)));
        let mut inside = true;
        for &(i, j, interval) in &self.pairs {
            let enc = match (arcs[i], arcs[j]) {
                (Some(ai), Some(aj)) => enclose_difference(ai, aj),
                _ => AngleInterval::FULL,
            };
            if arcs_disjoint(&enc, &interval) {
                return CellVerdict::Excluded;
            }
            inside = inside && arc_within(&enc, &interval);
        }
        if inside {
            CellVerdict::Inside
        } else {
            CellVerdict::Undecided
        }
    }
}

/// The verdict of the rings (their intersection, SPEC 3 (3.12)) on `cell`: sound, see
/// [`CellVerdict`]. A full ring (the whole circle) never excludes.
pub fn classify_cell(rings: &[Ring], cell: &Cell) -> CellVerdict {
    Layout::new(rings).verdict(cell, &mut Vec::new())
}

/// Refinement limits of [`exact_region`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RegionOptions {
    /// Number of quadtree levels below the prior box (cell side = prior side / 2^depth).
    pub depth: usize,
    /// Cap on the cells examined per level (the refinement stops when a level would exceed it).
    pub max_cells: usize,
}

impl Default for RegionOptions {
    fn default() -> Self {
        RegionOptions {
            depth: 16,
            max_cells: 200_000,
        }
    }
}

/// The certified enclosure of the exact feasible set M ∩ prior (SPEC 3), see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactRegion {
    /// A box containing M ∩ prior (hence its minimum box); `None`: M ∩ prior is proven empty.
    pub outer: Option<Box2>,
    /// A box contained in the minimum box of M ∩ prior (spanned by proven members); `None`
    /// when no member was proven (e.g. M thinner than the finest cells).
    pub inner: Option<Box2>,
    /// Cells proven inside M.
    pub cells_inside: usize,
    /// Undecided cells left at the last level examined.
    pub cells_undecided: usize,
    /// Cells examined in total.
    pub cells_examined: usize,
    /// The last level examined (below `depth` when `max_cells` stopped the refinement).
    pub depth_reached: usize,
}

impl ExactRegion {
    /// The exact set proven empty before any cell is examined (`outer` and `inner` `None`,
    /// every count 0); also the start of the refinement, whose counts and boxes it fills in.
    const PROVEN_EMPTY: ExactRegion = ExactRegion {
        outer: None,
        inner: None,
        cells_inside: 0,
        cells_undecided: 0,
        cells_examined: 0,
        depth_reached: 0,
    };
}

#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        x0: f64::INFINITY,
        x1: f64::NEG_INFINITY,
        y0: f64::INFINITY,
        y1: f64::NEG_INFINITY,
    };

    fn add(&mut self, c: &Cell) {
        self.x0 = self.x0.min(c.x0);
        self.x1 = self.x1.max(c.x1);
        self.y0 = self.y0.min(c.y0);
        self.y1 = self.y1.max(c.y1);
    }

    fn merge(&mut self, b: &Bounds) {
        self.add(&Cell {
            x0: b.x0,
            x1: b.x1,
            y0: b.y0,
            y1: b.y1,
        });
    }

    fn to_box(self, outward: bool) -> Result<Option<Box2>> {
        if self.x0 > self.x1 {
            return Ok(None);
        }
        let b = Box2::new(
            Vector2::new(self.x0, self.y0),
            Vector2::new(self.x1, self.y1),
        )?;
        if outward {
            return Ok(Some(b));
        }
        // Inner: Box2::new rounds its half-widths outward; shrink back inside [lower, upper].
        let c = *b.center();
        let h = Vector2::new(
            (self.x1 - c.x).min(c.x - self.x0).max(0.0),
            (self.y1 - c.y).min(c.y - self.y0).max(0.0),
        );
        let shrink = |v: f64, m: f64| (v - 4.0 * f64::EPSILON * (m + v)).max(0.0);
        let h = Vector2::new(shrink(h.x, c.x.abs()), shrink(h.y, c.y.abs()));
        Ok(Some(Box2::from_center(c, h)?))
    }
}

/// Outer and inner boxes of the exact feasible set `∩ rings ∩ prior` by quadtree refinement
/// (SPEC 8 E1's reference; SPEC 3 rings, absolute or relative bounds alike).
///
/// Guarantee: every point of the prior that satisfies every ring exactly (in real arithmetic,
/// up to [`ANGLE_PAD`]) lies in `outer`; `inner` is spanned by points proven to satisfy every
/// ring, so it lies inside the minimum box of the exact set. `outer` is `None` only when the
/// exact set is proven empty. Errors on `depth` > [`MAX_DEPTH`]. Cost: at most `depth * max_cells` cell verdicts of O(m + pairs).
pub fn exact_region(rings: &[Ring], prior: &Box2, options: RegionOptions) -> Result<ExactRegion> {
    if options.depth > MAX_DEPTH {
        return Err(Error::Invalid(format!(
            "depth {} is beyond {MAX_DEPTH} (cells below the double-precision spacing)",
            options.depth
        )));
    }
    let lower = prior.lower();
    let upper = prior.upper();
    let root = Cell::new(lower.x, upper.x, lower.y, upper.y)?;
    let layout = Layout::new(rings);
    let mut arcs = Vec::with_capacity(layout.points.len());
    let mut inner = Bounds::EMPTY;
    let mut level = vec![root];
    let mut next: Vec<Cell> = Vec::new();
    let mut result = ExactRegion::PROVEN_EMPTY;
    let mut undecided: Vec<Cell> = Vec::new();
    for d in 0..=options.depth {
        result.depth_reached = d;
        undecided.clear();
        for cell in &level {
            if cell.within(&inner) {
                continue; // can change neither bound
            }
            result.cells_examined += 1;
            match layout.verdict(cell, &mut arcs) {
                CellVerdict::Excluded => {}
                CellVerdict::Inside => {
                    result.cells_inside += 1;
                    inner.add(cell);
                }
                CellVerdict::Undecided => {
                    let c = Cell::point(cell.center());
                    if layout.verdict(&c, &mut arcs) == CellVerdict::Inside {
                        inner.add(&c);
                    }
                    undecided.push(*cell);
                }
            }
        }
        if d == options.depth || 4 * undecided.len() > options.max_cells {
            break;
        }
        next.clear();
        next.extend(undecided.iter().flat_map(|c| c.split()));
        std::mem::swap(&mut level, &mut next);
    }
    let mut outer = inner;
    for c in &undecided {
        outer.add(c);
    }
    outer.merge(&inner);
    result.cells_undecided = undecided.len();
    result.outer = outer.to_box(true)?;
    result.inner = inner.to_box(false)?;
    Ok(result)
}

/// [`exact_region`] of pair measurements (the rings [`VisualAngleLocalizer::update`] would
/// build: absolute bounds eps, or relative bounds rho when `relative`). A relative measurement
/// beyond (1 + rho) pi has no feasible angle: the exact set is then empty (`outer` = `None`).
/// Errors on a landmark index out of range or a pair of one landmark.
///
/// [`VisualAngleLocalizer::update`]: super::VisualAngleLocalizer::update
pub fn exact_region_of_pairs(
    landmarks: &[Vector2<f64>],
    meas: &[PairMeasurement],
    relative: bool,
    prior: &Box2,
    options: RegionOptions,
) -> Result<ExactRegion> {
    let m = landmarks.len();
    let mut rings = Vec::with_capacity(meas.len());
    for k in meas {
        if k.i >= m || k.j >= m || k.i == k.j {
            return Err(Error::Invalid(format!(
                "invalid landmark pair ({}, {}) with {m} landmarks",
                k.i, k.j
            )));
        }
        let (li, lj) = (landmarks[k.i], landmarks[k.j]);
        if relative {
            match Ring::relative(li, lj, k.angle, k.bound) {
                Ok(r) => rings.push(r),
                Err(Error::Empty { .. }) => return Ok(ExactRegion::PROVEN_EMPTY),
                Err(e) => return Err(e),
            }
        } else {
            rings.push(Ring::absolute(li, lj, k.angle, k.bound)?);
        }
    }
    exact_region(&rings, prior, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::localization::visual_angle;
    use std::f64::consts::PI;

    fn lm() -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(-8.0, 5.0),
            Vector2::new(7.0, 6.0),
            Vector2::new(2.0, -9.0),
            Vector2::new(-6.0, -7.0),
        ]
    }

    fn rings(truth: Vector2<f64>, eps: f64) -> Vec<Ring> {
        let l = lm();
        let mut out = Vec::new();
        for i in 0..l.len() {
            for j in i + 1..l.len() {
                let t = visual_angle(&l[i], &l[j], &truth);
                out.push(Ring::absolute(l[i], l[j], t + 0.7 * eps, eps).unwrap());
            }
        }
        out
    }

    #[test]
    fn enclosure_contains_sampled_angles_across_the_cut() {
        // A cell straddling the ray behind l_i (theta near ±pi) and one next to it.
        let li = Vector2::new(0.0, 0.0);
        let lj = Vector2::new(3.0, 0.0);
        for cell in [
            Cell::new(-2.0, -1.0, -0.5, 0.5).unwrap(),
            Cell::new(1.0, 2.0, -0.25, 0.25).unwrap(),
            Cell::new(4.0, 5.0, 1.0, 2.0).unwrap(),
        ] {
            let enc = visual_angle_enclosure(&li, &lj, &cell);
            assert!(!enc.is_full());
            for a in 0..=20 {
                for b in 0..=20 {
                    let p = Vector2::new(
                        cell.x0 + (cell.x1 - cell.x0) * a as f64 / 20.0,
                        cell.y0 + (cell.y1 - cell.y0) * b as f64 / 20.0,
                    );
                    assert!(
                        enc.contains(visual_angle(&li, &lj, &p), 0.0),
                        "{cell:?} {p:?}"
                    );
                }
            }
        }
        // The segment between the landmarks has theta = pi: the enclosure crosses ±pi.
        let enc = visual_angle_enclosure(&li, &lj, &Cell::new(1.0, 2.0, -0.25, 0.25).unwrap());
        assert!(enc.contains(PI, 0.0) && enc.contains(-PI + 1e-9, 0.0));
    }

    #[test]
    fn landmark_in_cell_gives_the_whole_circle() {
        let cell = Cell::new(-1.0, 1.0, -1.0, 1.0).unwrap();
        let e = visual_angle_enclosure(&Vector2::new(0.5, 1.0), &Vector2::new(5.0, 5.0), &cell);
        assert!(e.is_full());
    }

    #[test]
    fn region_brackets_the_truth_and_the_localizer() {
        let truth = Vector2::new(0.3, -0.4);
        let rs = rings(truth, 0.02);
        let room = Box2::new(Vector2::new(-10.0, -10.0), Vector2::new(10.0, 10.0)).unwrap();
        let r = exact_region(&rs, &room, RegionOptions::default()).unwrap();
        let outer = r.outer.clone().unwrap();
        let inner = r.inner.clone().unwrap();
        assert!(outer.contains(&truth));
        for k in 0..2 {
            assert!(outer.lower()[k] <= inner.lower()[k] && inner.upper()[k] <= outer.upper()[k]);
        }
        // Refined to 20 m / 2^16: the two bounds agree to a few cells.
        let cell = 20.0 / 65536.0;
        for k in 0..2 {
            assert!(inner.lower()[k] - outer.lower()[k] < 8.0 * cell, "{r:?}");
            assert!(outer.upper()[k] - inner.upper()[k] < 8.0 * cell, "{r:?}");
        }
    }

    #[test]
    fn contradictory_rings_are_proven_empty() {
        let l = lm();
        let t23 = visual_angle(&l[2], &l[3], &Vector2::new(0.3, -0.4));
        let rs = [
            Ring::absolute(l[0], l[1], 0.5, 0.01).unwrap(),
            Ring::absolute(l[0], l[1], -2.0, 0.01).unwrap(),
            // Excludes the cells at l0 and l1, which the (0, 1) rings cannot.
            Ring::absolute(l[2], l[3], t23, 0.01).unwrap(),
        ];
        let room = Box2::new(Vector2::new(-10.0, -10.0), Vector2::new(10.0, 10.0)).unwrap();
        let r = exact_region(&rs, &room, RegionOptions::default()).unwrap();
        assert!(r.outer.is_none() && r.inner.is_none(), "{r:?}");
    }
}
