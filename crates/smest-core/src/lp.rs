//! LP front-ends to clarabel, with bounds certified by weak duality.
//!
//! - [`CertifiedLp`]: a sparse LP `minimize q'x` s.t. `A x + s = b` (equality rows first, then
//!   `a_i x <= b_i`) with a-priori variable bounds, built once and minimised for several
//!   objectives (clarabel's `update_q` keeps the KKT structure and its symbolic factorisation).
//!   Every result carries a rigorous lower bound of the exact optimum from the solver's dual
//!   point ([`certificate::safe_lower_bound`], Neumaier–Shcherbina), whatever the solver's
//!   status; an infeasibility claim is accepted only with a Farkas certificate.
//! - [`DenseLp`]: a small dense LP (membership tests, the test oracles); its `AlmostSolved`
//!   answers are accepted only when the certificate confirms near-optimality.

pub mod certificate;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

pub use certificate::{next_down, next_up, proves_infeasible, safe_lower_bound, LpRows};

use crate::{Error, Result};

/// The solver settings used by default: quiet, 200 iterations, no presolve (so that the
/// objective can be updated in place).
pub fn default_settings() -> Result<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .presolve_enable(false)
        .build()
        .map_err(|e| Error::Solver(format!("{e:?}")))
}

/// A sparse LP in clarabel's form with the data its certificates need.
#[derive(Debug, Clone)]
pub struct SparseLp {
    /// Constraint matrix (m x n, CSC): `equalities` equality rows, then `a_i x <= b_i`.
    pub a: CscMatrix<f64>,
    /// Right-hand side as given to the solver (finite).
    pub b: Vec<f64>,
    /// Per row, a bound on `|b_exact - b|` when `b` was rounded (empty: `b` is exact).
    pub b_radius: Vec<f64>,
    /// Number of leading equality rows.
    pub equalities: usize,
    /// A-priori bounds containing every feasible point (they need not be constraints; the
    /// certificate is as tight as they are only through the dual residual, so loose bounds
    /// cost little). Infinite bounds are legal (the bound is then finite only if the residual
    /// against that variable is exactly 0).
    pub bounds: Vec<(f64, f64)>,
}

impl SparseLp {
    fn rows(&self) -> LpRows<'_> {
        LpRows {
            a: &self.a,
            b: &self.b,
            b_radius: &self.b_radius,
            equalities: self.equalities,
            bounds: &self.bounds,
        }
    }

    fn validate(&self) -> Result<()> {
        let (m, n) = (self.a.m, self.a.n);
        if self.b.len() != m
            || !(self.b_radius.is_empty() || self.b_radius.len() == m)
            || self.bounds.len() != n
            || self.equalities > m
        {
            return Err(Error::Invalid("LP data have inconsistent lengths".into()));
        }
        if self
            .b
            .iter()
            .chain(self.a.nzval.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::Invalid("LP data must be finite".into()));
        }
        Ok(())
    }
}

/// The outcome of one [`CertifiedLp::minimize`].
#[derive(Debug, Clone)]
pub struct LpBound {
    /// A rigorous lower bound of the exact minimum (weak duality, directed rounding). `-inf`
    /// when the solver's dual point gives none (then the caller falls back to its a-priori
    /// bound).
    pub lower: f64,
    /// The objective at the solver's primal point: the minimum up to the solver's tolerance
    /// (the point is feasible only up to that tolerance: not a certified value).
    pub primal: f64,
    /// The solver's primal point.
    pub x: Vec<f64>,
    /// The solver's status (informative: the bound does not depend on it).
    pub status: SolverStatus,
    /// Interior-point iterations used.
    pub iterations: u32,
}

/// A [`SparseLp`] with a clarabel solver built once, minimised for several objectives.
pub struct CertifiedLp {
    lp: SparseLp,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
}

impl CertifiedLp {
    /// Validate `lp`; the solver is built at the first [`Self::minimize`].
    pub fn new(lp: SparseLp) -> Result<Self> {
        Self::with_settings(lp, default_settings()?)
    }

    /// [`Self::new`] with explicit solver settings (presolve is switched off: the objective is
    /// updated in place).
    pub fn with_settings(lp: SparseLp, mut settings: DefaultSettings<f64>) -> Result<Self> {
        lp.validate()?;
        settings.presolve_enable = false;
        settings.input_sparse_dropzeros = false;
        Ok(CertifiedLp {
            lp,
            settings,
            solver: None,
        })
    }

    /// The LP.
    pub fn problem(&self) -> &SparseLp {
        &self.lp
    }

    /// Minimise `q'x`. Guarantee: `lower <= exact minimum` for the exact LP data (with `b`
    /// anywhere in its radius) whenever the a-priori bounds hold. [`Error::Empty`] only when
    /// the solver reports infeasibility *and* its certificate proves it; an infeasibility claim
    /// without a proof is an [`Error::Solver`]. Cost: one interior-point solve (the symbolic
    /// factorisation is shared between calls) plus O(nnz) for the certificate.
    pub fn minimize(&mut self, q: &[f64]) -> Result<LpBound> {
        self.minimize_with(q, |_, _| {})
    }

    /// [`Self::minimize`] with a problem-specific improvement of the dual point:
    /// `repair(q, z)` may change `z` in any way (e.g. recompute the equality duals so that the
    /// dual residual vanishes on variables with loose a-priori bounds); the bound is the better
    /// of the certificates of the solver's and the repaired point, so a repair can only help
    /// and never affects validity.
    pub fn minimize_with(
        &mut self,
        q: &[f64],
        repair: impl Fn(&[f64], &mut [f64]),
    ) -> Result<LpBound> {
        let n = self.lp.a.n;
        if q.len() != n || q.iter().any(|v| !v.is_finite()) {
            return Err(Error::Invalid(
                "LP objective: wrong length or non-finite".into(),
            ));
        }
        let solver = match &mut self.solver {
            Some(s) => {
                s.update_q(&q.to_vec())
                    .map_err(|e| Error::Solver(format!("{e:?}")))?;
                s
            }
            slot => {
                let p = CscMatrix::<f64>::zeros((n, n));
                let e = self.lp.equalities;
                let mut cones = Vec::new();
                if e > 0 {
                    cones.push(SupportedConeT::ZeroConeT(e));
                }
                if self.lp.a.m > e {
                    cones.push(SupportedConeT::NonnegativeConeT(self.lp.a.m - e));
                }
                let s = DefaultSolver::new(
                    &p,
                    q,
                    &self.lp.a,
                    &self.lp.b,
                    &cones,
                    self.settings.clone(),
                )
                .map_err(|e| Error::Solver(format!("{e:?}")))?;
                slot.insert(s)
            }
        };
        solver.solve();
        let sol = &solver.solution;
        let rows = self.lp.rows();
        let mut z = sol.z.clone();
        match sol.status {
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                let proved = proves_infeasible(&rows, &z) || {
                    repair(&vec![0.0; n], &mut z);
                    proves_infeasible(&rows, &z)
                };
                if proved {
                    Err(Error::empty())
                } else {
                    Err(Error::Solver(format!(
                        "{:?} without a valid infeasibility certificate",
                        sol.status
                    )))
                }
            }
            status => {
                let raw = safe_lower_bound(&rows, q, &z);
                repair(q, &mut z);
                let lower = raw.max(safe_lower_bound(&rows, q, &z));
                let primal = sol.x.iter().zip(q).map(|(x, c)| x * c).sum::<f64>();
                Ok(LpBound {
                    lower,
                    primal,
                    x: sol.x.clone(),
                    status,
                    iterations: sol.iterations,
                })
            }
        }
    }
}

/// A dense LP in inequality / equality form. Rows are constraint coefficient vectors.
#[derive(Debug, Clone, Default)]
pub struct DenseLp {
    /// Objective coefficients (length = number of variables).
    pub objective: Vec<f64>,
    /// Equality rows `a . x = b`.
    pub equalities: Vec<(Vec<f64>, f64)>,
    /// Inequality rows `a . x <= b`.
    pub inequalities: Vec<(Vec<f64>, f64)>,
    /// Optional a-priori bounds of the variables (empty: unknown), used by the certificate.
    pub bounds: Vec<(f64, f64)>,
}

/// The optimum of a [`DenseLp`].
#[derive(Debug, Clone)]
pub struct LpSolution {
    /// Optimal point (feasible up to the solver's tolerance).
    pub x: Vec<f64>,
    /// Optimal objective value at `x`.
    pub objective: f64,
    /// A rigorous lower bound of the exact optimum (`-inf` when none could be certified, e.g.
    /// without variable bounds).
    pub lower_bound: f64,
}

impl DenseLp {
    /// An LP with `n` variables and zero objective.
    pub fn new(n: usize) -> Self {
        DenseLp {
            objective: vec![0.0; n],
            ..Default::default()
        }
    }

    /// The LP in CSC form.
    fn sparse(&self) -> Result<SparseLp> {
        let n = self.objective.len();
        let rows: Vec<&(Vec<f64>, f64)> = self
            .equalities
            .iter()
            .chain(self.inequalities.iter())
            .collect();
        if rows.iter().any(|(a, _)| a.len() != n) {
            return Err(Error::Invalid(
                "LP row length differs from the number of variables".into(),
            ));
        }
        if !(self.bounds.is_empty() || self.bounds.len() == n) {
            return Err(Error::Invalid(
                "LP bounds length differs from the number of variables".into(),
            ));
        }
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for (i, (a, _)) in rows.iter().enumerate() {
                if a[j] != 0.0 {
                    rowval.push(i);
                    nzval.push(a[j]);
                }
            }
            colptr.push(rowval.len());
        }
        let bounds = if self.bounds.is_empty() {
            vec![(f64::NEG_INFINITY, f64::INFINITY); n]
        } else {
            self.bounds.clone()
        };
        Ok(SparseLp {
            a: CscMatrix::new(rows.len(), n, colptr, rowval, nzval),
            b: rows.iter().map(|(_, b)| *b).collect(),
            b_radius: Vec::new(),
            equalities: self.equalities.len(),
            bounds,
        })
    }

    /// Solve with clarabel. Solved: the optimum. `AlmostSolved`: accepted only when the
    /// certified lower bound is within `1e-7 (1 + |objective|)` of the objective. Any other
    /// status is an [`Error::Solver`]; infeasible is [`Error::Empty`] only with a Farkas
    /// certificate (which needs [`DenseLp::bounds`]), else [`Error::Solver`].
    pub fn solve(&self) -> Result<LpSolution> {
        let (sol, rejected) = self.solve_point()?;
        match rejected {
            None => Ok(sol),
            Some(why) => Err(Error::Solver(why)),
        }
    }

    /// As [`DenseLp::solve`], but a point the solver stopped at without the optimality
    /// certificate is returned too, with the reason `solve` rejects it (`None`: certified).
    /// Only for callers that verify the point themselves (e.g. a membership certificate
    /// whose residual is computed directly).
    pub fn solve_point(&self) -> Result<(LpSolution, Option<String>)> {
        let mut lp = CertifiedLp::new(self.sparse()?)?;
        let r = lp.minimize(&self.objective)?;
        let gap_ok = r.primal - r.lower <= 1e-7 * (1.0 + r.primal.abs());
        let rejected = match r.status {
            SolverStatus::Solved => None,
            SolverStatus::AlmostSolved if gap_ok => None,
            s => Some(format!("{s:?} (certified gap {:.3e})", r.primal - r.lower)),
        };
        let sol = LpSolution {
            x: r.x,
            objective: r.primal,
            lower_bound: r.lower,
        };
        Ok((sol, rejected))
    }
}
