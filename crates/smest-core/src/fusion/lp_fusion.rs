//! Set-valued map fusion by linear programming (SPEC 6.2, (5.5)-(5.7)).
//!
//! All maps share the compass direction, so they differ only by an unknown translation and a box
//! map splits into an x problem and a y problem. On one axis, map `i` bounds feature `j` in
//! `[C^i_{j-}, C^i_{j+}]`, hence every pair: `x_j - x_k` lies in
//! `[L_jk, U_jk] = [max_i (C^i_{j-} - C^i_{k+}), min_i (C^i_{j+} - C^i_{k-})]` (5.5).
//! The fused map `[m_k, M_k]` solves (5.6)-(5.7):
//! `minimize sum_k (M_k - m_k)` s.t. `m_j - M_k <= L_jk`, `M_j - m_k >= U_jk` (j > k),
//! `m_k <= M_k`, `m_anchor = 0`, solved with clarabel (one LP per axis).
//!
//! Beyond the SPEC (documented choices):
//! - A map that did not see a feature (infinite bounds) gives no constraint on it. The pair
//!   bounds are then closed under chaining (`x_j - x_k <= (x_j - x_l) + (x_l - x_k)`,
//!   Floyd–Warshall, O(N^3)), which relates features no single map saw together and is needed
//!   for soundness then. Closing only tightens bounds the truth satisfies, which relaxes the LP:
//!   the optimum is never worse than the literal (5.6)-(5.7) and equals it for one map (whose
//!   bounds are already closed); with several maps it is often smaller (one map may bound
//!   `x_1 - x_0` tightly and another `x_2 - x_1`). The Python tests check the optimum against
//!   scipy's `linprog` on the same closed bounds.
//! - The anchor (`m = 0`) is the first feature bounded by some map on that axis. Features not
//!   related to the anchor by any chain of maps stay unbounded (their offset is unknown).
//! - Contradictory maps (`L_jk > U_jk`, directly or through a chain) are reported with the
//!   feature pair: [`fuse_maps`] returns [`Error::MapInconsistent`] carrying it
//!   ([`find_inconsistency`] returns it as an [`Inconsistency`]).
//!
//! Guarantee: if every input map contains the true configuration up to a translation, so does
//! the fused map (proof: the LP constraints are exactly the containment condition of
//! [`crate::fusion::contains_up_to_translation`] for every configuration satisfying the pair
//! bounds). The LP solution is checked and repaired so that every constraint holds exactly in
//! floating point (lower bounds moved down, rounded outward); a repair larger than `1e-6` of the
//! problem's scale, or a clarabel status other than solved or almost solved, is an
//! [`Error::Solver`].
//! No certificate is needed here: the fused map is the repaired point itself, which
//! satisfies every constraint `m_j - M_k <= L_jk`, `m_j <= M_j` exactly for the stored doubles
//! (each cap `L_jk + M_k` rounded down, `L_jk` itself rounded outward), so soundness does not
//! depend on the solver's accuracy; the LP's objective value is never used as a bound (the
//! total uncertainty is recomputed from the repaired map). The solver's accuracy only affects
//! tightness.
//! Cost per axis: O(k N^2) for the bounds, O(N^3) for the closure, and an LP with 2N variables
//! and N^2 + 1 sparse rows (2 non-zeros each), built directly in CSC form.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::assignment::solve_by_assignment;
use super::map::BoxMap;
use crate::rounding::gamma;
use crate::{Error, Result};

/// Two maps (or a chain of maps) that cannot both contain the truth up to a translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inconsistency {
    /// The axis (0 = x, 1 = y).
    pub axis: usize,
    /// The feature pair `(j, k)`, `j < k`, whose offset bounds contradict.
    pub features: (usize, usize),
    /// By how much: `L_jk - U_jk > 0` (metres, in the maps' unit).
    pub gap: f64,
    /// `true` if two maps contradict directly on this pair; `false` if only a chain of pair
    /// bounds through other features does.
    pub direct: bool,
}

impl From<Inconsistency> for Error {
    /// [`Error::MapInconsistent`] with the same pair, axis, gap and kind.
    fn from(inc: Inconsistency) -> Self {
        Error::MapInconsistent {
            axis: inc.axis,
            feature_a: inc.features.0,
            feature_b: inc.features.1,
            gap: inc.gap,
            direct: inc.direct,
        }
    }
}

impl std::fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", Error::from(*self))
    }
}

/// Statistics of a fusion (SPEC 6.2 measures): total uncertainty (sum of the feature-box areas)
/// of every input and of the fused map, and the percentage reductions.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionStats {
    /// Total uncertainty of each input map (`+inf` if a feature is unbounded in it).
    pub inputs: Vec<f64>,
    /// Total uncertainty of the fused map.
    pub fused: f64,
    /// Mean of `inputs`.
    pub average: f64,
    /// Minimum of `inputs`.
    pub best: f64,
    /// `100 (average - fused) / average`; 0 when both are equal (both 0 or both infinite),
    /// 100 when the average is infinite and the fused total is not, `-inf` when the average
    /// is 0 and the fused total is not (the LP minimises widths, not areas).
    pub reduction_vs_average_pct: f64,
    /// The same against `best`.
    pub reduction_vs_best_pct: f64,
}

/// The result of [`fuse_maps`].
#[derive(Debug, Clone, PartialEq)]
pub struct Fusion {
    /// The fused map, in the frame where the anchor's lower bound is 0 (per axis).
    pub map: BoxMap,
    /// The anchor feature of each axis (`None` if no map bounds any feature on that axis).
    pub anchors: [Option<usize>; 2],
    /// Uncertainty statistics.
    pub stats: FusionStats,
}

/// Reduction in percent of `fused` against `reference` (see [`FusionStats`]).
pub fn reduction_pct(reference: f64, fused: f64) -> f64 {
    if reference == fused {
        0.0
    } else if reference.is_infinite() {
        100.0
    } else if reference == 0.0 {
        // fused > 0 = reference: an increase (possible: the LP minimises widths, not areas).
        f64::NEG_INFINITY
    } else {
        100.0 * (reference - fused) / reference
    }
}

/// The statistics of fusing `inputs` into `fused`.
pub fn fusion_statistics(inputs: &[BoxMap], fused: &BoxMap) -> FusionStats {
    let totals: Vec<f64> = inputs.iter().map(|m| m.total_uncertainty()).collect();
    let average = totals.iter().sum::<f64>() / totals.len().max(1) as f64;
    let best = totals.iter().cloned().fold(f64::INFINITY, f64::min);
    let f = fused.total_uncertainty();
    FusionStats {
        reduction_vs_average_pct: reduction_pct(average, f),
        reduction_vs_best_pct: reduction_pct(best, f),
        inputs: totals,
        fused: f,
        average,
        best,
    }
}

/// `a + b` rounded upward (an upper bound of the exact sum); `+inf` stays `+inf`.
#[inline]
fn add_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    if s.is_finite() {
        s + gamma(2) * (a.abs() + b.abs())
    } else {
        s
    }
}

/// Upper bounds `w[j n + k] >= x_j - x_k` on one axis (`+inf`: unknown), the closed form of
/// the pair intervals (5.5): `U_jk = w[j][k]`, `L_jk = -w[k][j]`.
pub(crate) struct PairBounds {
    n: usize,
    w: Vec<f64>,
}

impl PairBounds {
    /// The direct bounds (5.5) from every map, rounded outward. O(k N^2).
    pub(crate) fn from_maps(maps: &[BoxMap], axis: usize) -> Self {
        let n = maps.first().map_or(0, |m| m.len());
        let mut w = vec![f64::INFINITY; n * n];
        for j in 0..n {
            w[j * n + j] = 0.0;
        }
        for map in maps {
            let (lo, hi) = (map.lower(), map.upper());
            for j in 0..n {
                let hj = hi[j][axis];
                if hj == f64::INFINITY {
                    continue;
                }
                let row = &mut w[j * n..(j + 1) * n];
                for k in 0..n {
                    let lk = lo[k][axis];
                    if k == j || lk == f64::NEG_INFINITY {
                        continue;
                    }
                    let u = add_up(hj, -lk);
                    if u < row[k] {
                        row[k] = u;
                    }
                }
            }
        }
        PairBounds { n, w }
    }

    #[inline]
    fn get(&self, j: usize, k: usize) -> f64 {
        self.w[j * self.n + k]
    }

    /// The most contradictory pair (`U_jk + U_kj < 0` beyond rounding), if any.
    fn worst_pair(&self, axis: usize, direct: bool) -> Option<Inconsistency> {
        let mut worst: Option<Inconsistency> = None;
        for j in 0..self.n {
            for k in j + 1..self.n {
                let (a, b) = (self.get(j, k), self.get(k, j));
                if !(a.is_finite() && b.is_finite()) {
                    continue;
                }
                let s = a + b;
                if s < -gamma(2) * (a.abs() + b.abs()) && worst.is_none_or(|w| -s > w.gap) {
                    worst = Some(Inconsistency {
                        axis,
                        features: (j, k),
                        gap: -s,
                        direct,
                    });
                }
            }
        }
        worst
    }

    /// Floyd–Warshall closure with upward rounding: afterwards `w[j][k]` bounds `x_j - x_k`
    /// through every chain of pair bounds. O(N^3).
    fn close(&mut self) {
        let n = self.n;
        for l in 0..n {
            for j in 0..n {
                let wjl = self.w[j * n + l];
                if wjl == f64::INFINITY || j == l {
                    continue;
                }
                for k in 0..n {
                    let wlk = self.w[l * n + k];
                    if wlk == f64::INFINITY {
                        continue;
                    }
                    let c = add_up(wjl, wlk);
                    if c < self.w[j * n + k] {
                        self.w[j * n + k] = c;
                    }
                }
            }
        }
    }
}

/// Whether some feature-pair offset bounds contradict (directly between maps first, then
/// through chains), on either axis. Validates the maps like [`fuse_maps`].
pub fn find_inconsistency(maps: &[BoxMap]) -> Result<Option<Inconsistency>> {
    validate(maps)?;
    for axis in 0..2 {
        let mut b = PairBounds::from_maps(maps, axis);
        if let Some(inc) = b.worst_pair(axis, true) {
            return Ok(Some(inc));
        }
        b.close();
        if let Some(inc) = b.worst_pair(axis, false) {
            return Ok(Some(inc));
        }
    }
    Ok(None)
}

fn validate(maps: &[BoxMap]) -> Result<()> {
    let first = maps
        .first()
        .ok_or_else(|| Error::Invalid("map fusion needs at least one map".into()))?;
    for m in maps {
        if m.len() != first.len() {
            return Err(Error::Dimension {
                what: "map",
                expected: format!("{} features", first.len()),
                got: format!("{} features", m.len()),
            });
        }
    }
    Ok(())
}

/// SPEC 6.2: fuse `k >= 1` box maps of the same `N` features (each in its own translated frame,
/// shared compass) into one map, by the two LPs (5.6)-(5.7) solved with clarabel.
///
/// Guarantee: if every input contains the true configuration up to a translation, the fused map
/// does too. Tightness: the optimum of the LP (up to clarabel's tolerance and the outward repair).
/// Errors: no map or maps of different sizes; contradictory maps ([`Error::MapInconsistent`],
/// naming the feature pair and axis, see [`find_inconsistency`]); a clarabel failure
/// ([`Error::Solver`]).
pub fn fuse_maps(maps: &[BoxMap]) -> Result<Fusion> {
    fuse_maps_with(maps, FusionMethod::Clarabel)
}

/// How the fusion LP (5.6)-(5.7) is solved. Both give an optimum (the same optimal value; the
/// optimal point may differ when it is not unique) and go through the same exact repair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FusionMethod {
    /// Interior point with clarabel (SPEC 6.2), the default: a central optimum.
    #[default]
    Clarabel,
    /// Exact, through the LP's dual, an assignment problem (Kuhn–Munkres, O(N^3), see
    /// `assignment.rs`): a vertex optimum, and much faster for large N.
    Assignment,
}

/// [`fuse_maps`] with the LP solved by `method`.
pub fn fuse_maps_with(maps: &[BoxMap], method: FusionMethod) -> Result<Fusion> {
    validate(maps)?;
    let n = maps[0].len();
    let mut anchors = [None, None];
    let mut problems: [Option<AxisProblem>; 2] = [None, None];
    for axis in 0..2 {
        let mut b = PairBounds::from_maps(maps, axis);
        if let Some(inc) = b.worst_pair(axis, true) {
            return Err(inc.into());
        }
        b.close();
        if let Some(inc) = b.worst_pair(axis, false) {
            return Err(inc.into());
        }
        let anchor = (0..n).find(|&j| {
            maps.iter()
                .any(|m| m.lower()[j][axis].is_finite() && m.upper()[j][axis].is_finite())
        });
        let Some(a) = anchor else { continue };
        anchors[axis] = Some(a);
        let comp: Vec<usize> = (0..n)
            .filter(|&k| b.get(a, k).is_finite() && b.get(k, a).is_finite())
            .collect();
        problems[axis] = Some(AxisProblem::new(b, comp));
    }
    let mut lower = vec![[f64::NEG_INFINITY; 2]; n];
    let mut upper = vec![[f64::INFINITY; 2]; n];
    let mut store = |axis: usize, p: &AxisProblem, x: Vec<f64>| -> Result<()> {
        let (m, big_m) = finish_axis(p, &x, axis)?;
        for (i, &j) in p.comp.iter().enumerate() {
            lower[j][axis] = m[i];
            upper[j][axis] = big_m[i];
        }
        Ok(())
    };
    match &problems {
        _ if method == FusionMethod::Assignment => {
            for (axis, p) in problems.iter().enumerate() {
                if let Some(p) = p {
                    store(axis, p, solve_by_assignment(p.comp.len(), &p.lb))?;
                }
            }
        }
        // Same features on both axes (the usual case): one LP structure, two right-hand sides.
        [Some(px), Some(py)] if px.comp == py.comp => {
            let mut xs = solve_lps(px.comp.len(), &[&px.lb, &py.lb])?.into_iter();
            let (x0, x1) = (xs.next().unwrap_or_default(), xs.next().unwrap_or_default());
            store(0, px, x0)?;
            store(1, py, x1)?;
        }
        _ => {
            for (axis, p) in problems.iter().enumerate() {
                if let Some(p) = p {
                    let x = solve_lps(p.comp.len(), &[&p.lb])?.pop().unwrap_or_default();
                    store(axis, p, x)?;
                }
            }
        }
    }
    let fused = BoxMap::new(lower, upper)?;
    let stats = fusion_statistics(maps, &fused);
    Ok(Fusion {
        map: fused,
        anchors,
        stats,
    })
}

/// One axis of a fusion: the closed pair bounds, the features related to the anchor
/// (`comp[0]` is the anchor) and the scaled LP right-hand sides `lb[j c + k] = L_jk / scale`.
struct AxisProblem {
    bounds: PairBounds,
    comp: Vec<usize>,
    scale: f64,
    lb: Vec<f64>,
}

impl AxisProblem {
    fn new(bounds: PairBounds, comp: Vec<usize>) -> Self {
        let c = comp.len();
        let mut scale = 0.0f64;
        for &j in &comp {
            for &k in &comp {
                scale = scale.max(bounds.get(j, k).abs());
            }
        }
        if scale == 0.0 || !scale.is_finite() {
            scale = 1.0;
        }
        let lb = (0..c * c)
            .map(|jk| {
                let (j, k) = (jk / c, jk % c);
                if j == k {
                    0.0
                } else {
                    -bounds.get(comp[k], comp[j]) / scale
                }
            })
            .collect();
        AxisProblem {
            bounds,
            comp,
            scale,
            lb,
        }
    }

    /// `L_jk` (local indices, unscaled, rounded outward as stored).
    fn lower(&self, j: usize, k: usize) -> f64 {
        -self.bounds.get(self.comp[k], self.comp[j])
    }
}

/// Unscale an LP point `[m, M]` and repair it: `m_j <= min(M_j, min_k (L_jk + M_k))`, each
/// bound rounded down, so that every constraint `m_j - M_k <= L_jk` holds for the exact values.
/// A repair beyond `1e-6` of the scale is an [`Error::Solver`].
fn finish_axis(p: &AxisProblem, x: &[f64], axis: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let c = p.comp.len();
    let axis_name = ["x", "y"][axis.min(1)];
    if x.len() != 2 * c {
        return Err(Error::Solver(format!(
            "map fusion LP on the {axis_name} axis: wrong solution length"
        )));
    }
    let big_m: Vec<f64> = x[c..].iter().map(|v| v * p.scale).collect();
    let mut m: Vec<f64> = x[..c].iter().map(|v| v * p.scale).collect();
    if m.iter().chain(big_m.iter()).any(|v| !v.is_finite()) {
        return Err(Error::Solver(format!(
            "map fusion LP on the {axis_name} axis returned a non-finite point"
        )));
    }
    let mut violation = 0.0f64;
    for j in 0..c {
        let mut cap = big_m[j];
        for k in 0..c {
            if k != j {
                let (l, mk) = (p.lower(j, k), big_m[k]);
                let t = l + mk;
                cap = cap.min(t - gamma(2) * (l.abs() + mk.abs()));
            }
        }
        if cap < m[j] {
            violation = violation.max(m[j] - cap);
            m[j] = cap;
        }
    }
    if violation > 1e-6 * p.scale {
        return Err(Error::Solver(format!(
            "map fusion LP on the {axis_name} axis: the solution violates its constraints by \
             {violation:.3e} (scale {:.3e})",
            p.scale
        )));
    }
    Ok((m, big_m))
}

/// Solve (5.6)-(5.7) on `c` features for each right-hand side `lb[j c + k] = L_jk` (scaled):
/// variables `[m, M]`, rows `m_0 = 0`, `m_j - M_k <= L_jk` (all `j != k`), `m_j - M_j <= 0`.
/// The constraint matrix (2 non-zeros per row) is built column by column in CSC form and
/// factorized once: the second right-hand side reuses the solver (`update_b`). A lone
/// feature is the point 0 (no LP).
fn solve_lps(c: usize, lbs: &[&Vec<f64>]) -> Result<Vec<Vec<f64>>> {
    if c == 1 {
        return Ok(lbs.iter().map(|_| vec![0.0, 0.0]).collect());
    }
    let p_rows = c * (c - 1);
    let rows = 1 + p_rows + c;
    let row_of = |j: usize, k: usize| 1 + j * (c - 1) + if k < j { k } else { k - 1 };
    let mut colptr = Vec::with_capacity(2 * c + 1);
    let mut rowval = Vec::with_capacity(2 * p_rows + 2 * c + 1);
    let mut nzval = Vec::with_capacity(2 * p_rows + 2 * c + 1);
    colptr.push(0);
    // Columns m_j: the anchor row (j = 0), the pair rows (j, k) (contiguous), the width row.
    for j in 0..c {
        if j == 0 {
            rowval.push(0);
            nzval.push(1.0);
        }
        let start = 1 + j * (c - 1);
        for r in start..start + (c - 1) {
            rowval.push(r);
            nzval.push(1.0);
        }
        rowval.push(1 + p_rows + j);
        nzval.push(1.0);
        colptr.push(rowval.len());
    }
    // Columns M_k: the pair rows (j, k) for j != k (increasing j), the width row.
    for k in 0..c {
        for j in 0..c {
            if j != k {
                rowval.push(row_of(j, k));
                nzval.push(-1.0);
            }
        }
        rowval.push(1 + p_rows + k);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(rows, 2 * c, colptr, rowval, nzval);
    let rhs_of = |lb: &Vec<f64>| {
        let mut rhs = vec![0.0; rows];
        for j in 0..c {
            for k in 0..c {
                if j != k {
                    rhs[row_of(j, k)] = lb[j * c + k];
                }
            }
        }
        rhs
    };
    let mut q = vec![-1.0; c];
    q.extend(std::iter::repeat_n(1.0, c));
    let p = CscMatrix::<f64>::zeros((2 * c, 2 * c));
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(p_rows + c),
    ];
    // No presolve (every row is finite) so that `update_b` is allowed; no iterative refinement
    // (it doubles the cost; the solution is checked and repaired by `finish_axis` anyway).
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .presolve_enable(false)
        .iterative_refinement_enable(false)
        .build()
        .map_err(|e| Error::Solver(format!("{e:?}")))?;
    let mut out = Vec::with_capacity(lbs.len());
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs_of(lbs[0]), &cones, settings)
        .map_err(|e| Error::Solver(format!("{e:?}")))?;
    for (i, lb) in lbs.iter().enumerate() {
        if i > 0 {
            solver
                .update_b(&rhs_of(lb))
                .map_err(|e| Error::Solver(format!("{e:?}")))?;
        }
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            s => return Err(Error::Solver(format!("map fusion LP: {s:?}"))),
        }
        out.push(solver.solution.x.clone());
    }
    Ok(out)
}
