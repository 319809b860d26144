//! A small dense LP front-end to clarabel: `minimize q'x` subject to `A_eq x = b_eq`,
//! `A_le x <= b_le`. Used where the method asks for an LP (membership in degenerate
//! parallelotopes here; map fusion and pose refinement in later chapters).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::{Error, Result};

/// A dense LP in inequality / equality form. Rows are constraint coefficient vectors.
#[derive(Debug, Clone, Default)]
pub struct DenseLp {
    /// Objective coefficients (length = number of variables).
    pub objective: Vec<f64>,
    /// Equality rows `a . x = b`.
    pub equalities: Vec<(Vec<f64>, f64)>,
    /// Inequality rows `a . x <= b`.
    pub inequalities: Vec<(Vec<f64>, f64)>,
}

/// The optimum of a [`DenseLp`].
#[derive(Debug, Clone)]
pub struct LpSolution {
    /// Optimal point.
    pub x: Vec<f64>,
    /// Optimal objective value.
    pub objective: f64,
}

impl DenseLp {
    /// An LP with `n` variables and zero objective.
    pub fn new(n: usize) -> Self {
        DenseLp {
            objective: vec![0.0; n],
            ..Default::default()
        }
    }

    /// Solve with clarabel. A status other than solved (infeasible, unbounded, iteration
    /// limit, ...) is an [`Error::Solver`] (infeasible: [`Error::Empty`]), never a silent answer.
    pub fn solve(&self) -> Result<LpSolution> {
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
        let m = rows.len();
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
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let b: Vec<f64> = rows.iter().map(|(_, b)| *b).collect();
        let p = CscMatrix::<f64>::zeros((n, n));
        let mut cones = Vec::new();
        if !self.equalities.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.equalities.len()));
        }
        if !self.inequalities.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.inequalities.len()));
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|e| Error::Solver(format!("{e:?}")))?;
        let mut solver = DefaultSolver::new(&p, &self.objective, &a, &b, &cones, settings)
            .map_err(|e| Error::Solver(format!("{e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(LpSolution {
                x: solver.solution.x.clone(),
                objective: solver.solution.obj_val,
            }),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(Error::empty())
            }
            s => Err(Error::Solver(format!("{s:?}"))),
        }
    }
}
