//! Closed uniform B-splines of degree h (SPEC 7.1): S(u) = sum_i V_i B_i(u), u in [0, m), with
//! m control points and B_i(u) = N_h((u - i) mod m), N_h the cardinal B-spline on the integer
//! knots 0..h+1. Evaluation, the constant area matrix S of (6.17) and the metric H.
//!
//! S and H are circulant: S_ij = sum_p c(j - i + p m) with c(k) = integral N_h(x) N_h'(x - k) dx
//! (antisymmetric: c(-k) = -c(k)), and H_ij = (1/m) sum_p e(j - i + p m) with
//! e(k) = integral N_h(x) N_h(x - k) dx. The integrands are piecewise polynomials of degree
//! <= 2h on unit intervals, integrated by (h+1)-point Gauss-Legendre (exact for degree 2h+1),
//! so S and H are exact up to rounding (a few ulps).

use nalgebra::DMatrix;

use crate::{Error, Result};

/// Largest supported degree.
pub const MAX_DEGREE: usize = 7;

/// A closed uniform B-spline basis: degree h and m control points (m >= h + 1).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedBSpline {
    degree: usize,
    count: usize,
}

/// The cardinal B-spline N_p(x) of degree p on the knots 0, 1, .., p+1 (0 outside [0, p+1)).
pub fn cardinal(p: usize, x: f64) -> f64 {
    if !(0.0..(p as f64 + 1.0)).contains(&x) {
        return 0.0;
    }
    // vals[r] = N_q(x - r), built up from q = 0 (Cox-de Boor on integer knots).
    let mut vals = [0.0f64; MAX_DEGREE + 2];
    for (r, v) in vals.iter_mut().enumerate().take(p + 1) {
        let y = x - r as f64;
        *v = if (0.0..1.0).contains(&y) { 1.0 } else { 0.0 };
    }
    for q in 1..=p {
        for r in 0..=(p - q) {
            let y = x - r as f64;
            vals[r] = (y * vals[r] + (q as f64 + 1.0 - y) * vals[r + 1]) / q as f64;
        }
    }
    vals[0]
}

/// N_p'(x) = N_{p-1}(x) - N_{p-1}(x - 1) (p >= 1).
pub fn cardinal_derivative(p: usize, x: f64) -> f64 {
    if p == 0 {
        return 0.0;
    }
    cardinal(p - 1, x) - cardinal(p - 1, x - 1.0)
}

/// Gauss-Legendre nodes and weights on [0, 1] with `n` points (exact for degree 2n - 1).
pub(crate) fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut xs = Vec::with_capacity(n);
    let mut ws = Vec::with_capacity(n);
    for i in 0..n {
        // Newton on P_n from the Chebyshev-like guess.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        xs.push(0.5 * (1.0 - x));
        ws.push(1.0 / ((1.0 - x * x) * dp * dp));
    }
    (xs, ws)
}

impl ClosedBSpline {
    /// Degree `degree` in 1..=[`MAX_DEGREE`], `count` >= degree + 1 control points.
    pub fn new(degree: usize, count: usize) -> Result<Self> {
        if degree == 0 || degree > MAX_DEGREE {
            return Err(Error::Invalid(format!(
                "B-spline degree must be in 1..={MAX_DEGREE}, got {degree}"
            )));
        }
        if count < degree + 1 {
            return Err(Error::Invalid(format!(
                "a closed B-spline of degree {degree} needs at least {} control points, got {count}",
                degree + 1
            )));
        }
        Ok(ClosedBSpline { degree, count })
    }

    /// Degree h.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number m of control points (= number of spans; the parameter range is [0, m)).
    pub fn count(&self) -> usize {
        self.count
    }

    /// u reduced to [0, m).
    fn wrap(&self, u: f64) -> f64 {
        let m = self.count as f64;
        let r = u.rem_euclid(m);
        if r >= m {
            0.0
        } else {
            r
        }
    }

    /// The h+1 nonzero basis values at u: returns (i0, w) with B_{(i0 + k) mod m}(u) = w[k]
    /// (all zero for a non-finite u).
    pub fn basis(&self, u: f64) -> (usize, [f64; MAX_DEGREE + 1]) {
        self.basis_with(u, cardinal)
    }

    /// The h+1 nonzero values of dB_i/du at u, indexed as [`Self::basis`].
    pub fn basis_derivative(&self, u: f64) -> (usize, [f64; MAX_DEGREE + 1]) {
        self.basis_with(u, cardinal_derivative)
    }

    fn basis_with(&self, u: f64, f: fn(usize, f64) -> f64) -> (usize, [f64; MAX_DEGREE + 1]) {
        let (h, m) = (self.degree, self.count);
        let u = self.wrap(u);
        let j = (u.floor() as usize).min(m - 1);
        let t = u - j as f64;
        let mut w = [0.0; MAX_DEGREE + 1];
        // B_{j-k}(u) = N_h(t + k), k = 0..h; store in increasing index order i0 = j - h.
        for k in 0..=h {
            w[h - k] = f(h, t + k as f64);
        }
        ((j + m * (h + 1) - h) % m, w)
    }

    /// The curve point sum_i (x_i, y_i) B_i(u). Errors: x or y without m entries, u not finite.
    pub fn point(&self, x: &[f64], y: &[f64], u: f64) -> Result<(f64, f64)> {
        self.check(x, y, u)?;
        let (i0, w) = self.basis(u);
        Ok(self.combine(x, y, i0, &w))
    }

    /// The tangent dS/du at u (errors as [`Self::point`]).
    pub fn tangent(&self, x: &[f64], y: &[f64], u: f64) -> Result<(f64, f64)> {
        self.check(x, y, u)?;
        let (i0, w) = self.basis_derivative(u);
        Ok(self.combine(x, y, i0, &w))
    }

    fn check(&self, x: &[f64], y: &[f64], u: f64) -> Result<()> {
        if x.len() != self.count || y.len() != self.count {
            return Err(Error::Dimension {
                what: "control points",
                expected: format!("{} x and y values", self.count),
                got: format!("{} x, {} y", x.len(), y.len()),
            });
        }
        crate::check::finite_scalar(u, "curve parameter")
    }

    fn combine(&self, x: &[f64], y: &[f64], i0: usize, w: &[f64]) -> (f64, f64) {
        let (mut px, mut py) = (0.0, 0.0);
        for (k, wk) in w.iter().enumerate().take(self.degree + 1) {
            let i = (i0 + k) % self.count;
            px += wk * x[i];
            py += wk * y[i];
        }
        (px, py)
    }

    /// Circulant matrix M_ij = sum_p f(j - i + p m), with f(k) = 0 for |k| > h.
    fn circulant(&self, f: &[f64]) -> DMatrix<f64> {
        let (h, m) = (self.degree as i64, self.count as i64);
        DMatrix::from_fn(self.count, self.count, |i, j| {
            let mut s = 0.0;
            let d = j as i64 - i as i64;
            // All p with |d + p m| <= h.
            let lo = (-h - d).div_euclid(m) - 1;
            let hi = (h - d).div_euclid(m) + 1;
            for p in lo..=hi {
                let k = d + p * m;
                if k.abs() <= h {
                    s += f[(k + h) as usize];
                }
            }
            s
        })
    }

    /// integral_R g(x) dx of a product of shifted cardinal splines, by Gauss-Legendre on each
    /// unit interval of [0, h+1].
    fn integral(&self, g: impl Fn(f64) -> f64) -> f64 {
        let (xs, ws) = gauss_legendre(self.degree + 1);
        let mut total = 0.0;
        for a in 0..=self.degree {
            for (x, w) in xs.iter().zip(&ws) {
                total += w * g(a as f64 + x);
            }
        }
        total
    }

    /// The area matrix S of (6.17): S_ij = integral over [0, m) of B_i(u) B_j'(u) du, so that the
    /// signed area enclosed by the curve (positive counter-clockwise, y up) is X' S Y (Green's
    /// theorem). Antisymmetric by construction; exact up to rounding.
    pub fn area_matrix(&self) -> DMatrix<f64> {
        let h = self.degree as i64;
        let mut c = vec![0.0; (2 * h + 1) as usize];
        for k in 1..=h {
            let v = self.integral(|x| {
                cardinal(self.degree, x) * cardinal_derivative(self.degree, x - k as f64)
            });
            c[(h + k) as usize] = v;
            c[(h - k) as usize] = -v;
        }
        self.circulant(&c)
    }

    /// The B-spline metric H = (1/m) integral over [0, m) of B(u) B(u)' du (symmetric, positive
    /// definite): the norm of curve differences used by the shape-space pseudo-inverse.
    pub fn metric(&self) -> DMatrix<f64> {
        let h = self.degree as i64;
        let mut e = vec![0.0; (2 * h + 1) as usize];
        for k in 0..=h {
            let v =
                self.integral(|x| cardinal(self.degree, x) * cardinal(self.degree, x - k as f64));
            e[(h + k) as usize] = v;
            e[(h - k) as usize] = v;
        }
        self.circulant(&e) / self.count as f64
    }
}
