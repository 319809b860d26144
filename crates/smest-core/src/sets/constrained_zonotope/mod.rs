//! Constrained zonotopes CZ(G, c, A, b) = { c + G xi : |xi|_inf <= 1, A xi = b }, G n x m,
//! A k x m (Scott, Raimondo, Marseglia, Braatz, "Constrained zonotopes: a new tool for
//! set-based estimation and fault detection", Automatica 69, 2016). Closed under linear maps,
//! Minkowski sums and intersections with strips, exactly: the set class of the exact
//! recursion (2.20)-(2.21) of SPEC 2, kept at a bounded complexity by [`filter`].
//!
//! Kernels beside the type: [`hull`] (the interval hull: certified LP bounds by weak duality
//! and a sound interval propagation) and [`filter`] (the constrained-zonotope filter of SPEC 2).
//! Membership reuses the certified test of [`Zonotope::contains`] on the lifted zonotope
//! (Scott et al. 2016, Proposition 3): x is in CZ iff (x, b) is in Z([G; A], (c, 0)).
//!
//! Layering: this module uses `zonotope` (membership), `interval_box`, `lp` and the leaves;
//! no lower set imports it.

pub(crate) mod filter;
pub(crate) mod hull;

use nalgebra::{DMatrix, DVector};

use crate::check::{finite_vector, length};
use crate::{Error, IntervalBox, Result, Zonotope};

/// A constrained zonotope {c + G xi : |xi|_inf <= 1, A xi = b} (Scott et al. 2016).
///
/// `generators` is n x m, `constraints` k x m, `rhs` of length k; k = 0 is a zonotope. The set
/// may be empty (an inconsistent A xi = b); [`ConstrainedZonotope::propagated_hull`] and
/// [`ConstrainedZonotope::interval_hull`] report [`Error::Empty`] when that is certified.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedZonotope {
    center: DVector<f64>,
    generators: DMatrix<f64>,
    constraints: DMatrix<f64>,
    rhs: DVector<f64>,
}

impl ConstrainedZonotope {
    /// CZ(G, c, A, b). Errors on non-finite entries, n = 0, or mismatched shapes (G with n
    /// rows, A with the m columns of G, b with the k rows of A).
    pub fn new(
        center: DVector<f64>,
        generators: DMatrix<f64>,
        constraints: DMatrix<f64>,
        rhs: DVector<f64>,
    ) -> Result<Self> {
        if center.is_empty() {
            return Err(Error::Invalid(
                "a constrained zonotope needs dimension >= 1".into(),
            ));
        }
        length(generators.nrows(), center.len(), "generators (rows)")?;
        length(
            constraints.ncols(),
            generators.ncols(),
            "constraints (columns)",
        )?;
        length(rhs.len(), constraints.nrows(), "rhs")?;
        finite_vector(&center, "center")?;
        finite_vector(&generators, "generators")?;
        finite_vector(&constraints, "constraints")?;
        finite_vector(&rhs, "rhs")?;
        Ok(ConstrainedZonotope {
            center,
            generators,
            constraints,
            rhs,
        })
    }

    /// The zonotope Z(G, c) as a constrained zonotope without constraints (exact).
    pub fn from_zonotope(z: &Zonotope) -> Self {
        let m = z.generators().ncols();
        ConstrainedZonotope {
            center: z.center().clone(),
            generators: z.generators().clone(),
            constraints: DMatrix::zeros(0, m),
            rhs: DVector::zeros(0),
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.center.len()
    }

    /// Center c (not necessarily a point of the set).
    pub fn center(&self) -> &DVector<f64> {
        &self.center
    }

    /// Generators G (n x m).
    pub fn generators(&self) -> &DMatrix<f64> {
        &self.generators
    }

    /// Constraint matrix A (k x m).
    pub fn constraints(&self) -> &DMatrix<f64> {
        &self.constraints
    }

    /// Right-hand side b (length k).
    pub fn rhs(&self) -> &DVector<f64> {
        &self.rhs
    }

    /// The lifted zonotope Z([G; A], (c, 0)) of Scott et al. 2016: (x, b) is in it iff x is in
    /// the set. Exact (a copy).
    pub fn lifted(&self) -> Zonotope {
        let (n, k, m) = (self.dim(), self.rhs.len(), self.generators.ncols());
        let mut g = DMatrix::zeros(n + k, m);
        g.rows_mut(0, n).copy_from(&self.generators);
        g.rows_mut(n, k).copy_from(&self.constraints);
        let mut c = DVector::zeros(n + k);
        c.rows_mut(0, n).copy_from(&self.center);
        // Finite entries were checked at construction: `new` cannot fail.
        Zonotope::new(c, g).unwrap_or_else(|_| unreachable!("finite by construction"))
    }

    /// Whether `x` is in the set, up to the relative tolerance of [`Zonotope::contains`]
    /// (certified on the lifted point (x, b), Scott et al. 2016, Proposition 3). `false` for a
    /// point of the wrong length or with non-finite entries.
    pub fn contains(&self, x: &DVector<f64>) -> bool {
        if x.len() != self.dim() || x.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let k = self.rhs.len();
        let mut p = DVector::zeros(self.dim() + k);
        p.rows_mut(0, self.dim()).copy_from(x);
        p.rows_mut(self.dim(), k).copy_from(&self.rhs);
        self.lifted().contains(&p)
    }

    /// This set reduced to `limits` (constraint elimination, then the lifted generator
    /// reduction of [`filter`]; Scott et al. 2016, sections 4.2-4.3): contains it.
    /// [`Error::Empty`] when the propagation proves the set empty.
    pub fn reduce(&self, limits: filter::CzLimits) -> Result<Self> {
        filter::reduce_to(self, limits)
    }

    /// This set intersected exactly with the strip |d'x - y| <= e (one new row and, for
    /// e > 0, one new generator; Scott et al. 2016, generalized intersection), then reduced
    /// to `limits`. Contains the exact intersection; [`Error::Empty`] when it is certified
    /// empty. Validates `d` (length n, finite), `y` (finite) and `e` (finite, >= 0).
    pub fn intersect_strip(
        &self,
        d: &DVector<f64>,
        y: f64,
        e: f64,
        limits: filter::CzLimits,
    ) -> Result<Self> {
        length(d.len(), self.dim(), "strip normal")?;
        finite_vector(d, "strip normal")?;
        crate::check::finite_scalar(y, "strip value")?;
        crate::check::finite_scalar(e, "strip half-width")?;
        crate::check::nonnegative(e, "strip half-width")?;
        let (y, e) = (DVector::from_element(1, y), DVector::from_element(1, e));
        filter::measurement_update(self, limits, std::slice::from_ref(d), &y, &e)
    }

    /// The time update (2.20) `A Z + B u ⊕ Z(W, 0)`, exact, then reduced to `limits`:
    /// contains the exact image. Validates shapes and finiteness.
    pub fn time_update(
        &self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        u: &DVector<f64>,
        w: &DMatrix<f64>,
        limits: filter::CzLimits,
    ) -> Result<Self> {
        crate::check::time_update_args(self.dim(), a, b, u, w)?;
        filter::time_update(self, limits, a, b, u, w)
    }

    /// The interval hull (the minimum box containing the set) up to the LP solver's accuracy,
    /// never smaller than the exact hull: per coordinate two LPs (clarabel), each bound
    /// certified by weak duality with directed rounding ([`hull`]); the propagated hull where
    /// a certificate is looser. [`Error::Empty`] when the set is certified empty. Cost 2n
    /// interior-point solves of m variables and k + 2m rows.
    pub fn interval_hull(&self) -> Result<IntervalBox> {
        hull::interval_hull(self)
    }

    /// A cheaper interval hull: |xi| bounds tightened by interval constraint propagation on
    /// A xi = b (outward rounded), then c + G E. Contains the set (never the exact hull's
    /// tightness); [`Error::Empty`] when the propagation proves the set empty. Cost
    /// O(sweeps k m + n m).
    pub fn propagated_hull(&self) -> Result<IntervalBox> {
        hull::propagated_hull(self)
    }

    /// The interval hull by [`Self::interval_hull`]; for a set certified empty, or an LP
    /// that could not be built, the zonotope hull B(c, |G| 1) that ignores the constraints
    /// (so that the box always contains the set).
    pub fn bounding_box(&self) -> IntervalBox {
        self.interval_hull().unwrap_or_else(|_| {
            Zonotope::new(self.center.clone(), self.generators.clone())
                .map(|z| z.bounding_box())
                .unwrap_or_else(|_| unreachable!("finite by construction"))
        })
    }
}
