//! The affine shape space of a planar contour (SPEC 7.1, (6.4)-(6.7), (6.17)-(6.21)).
//!
//! Q = [t_x, t_y, s r11, s r22, s r21, s r12]; with the template control points (X_bar, Y_bar)
//! taken relative to the reference point (c_x, c_y) (the mean of the template control points),
//! the control points are X = c_x + t_x + Q3 X_bar + Q6 Y_bar, Y = c_y + t_y + Q4 Y_bar + Q5 X_bar,
//! i.e. [X; Y] - [c_x; c_y] = W Q. Q0 = [0, 0, 1, 1, 0, 0] is the template.
//!
//! Area (6.20): A(Q) = Q' K Q with K = Wx' S Wy (Wx, Wy the two block rows of W); area rate
//! (6.21): dA/dt = Q' (K + K') Q_dot. Every column of W is zero in one of its two blocks, so
//! K_ii = 0 exactly: A is multilinear (affine in each coordinate), which Theorem 6.1 needs. The
//! translation rows and columns of K are exactly zero (S 1 = 0 and 1' S = 0: sum_j B_j = 1).

use nalgebra::{DMatrix, DVector};

use super::bspline::ClosedBSpline;
use crate::check::finite_vector;
use crate::{Error, Result};

/// Dimension of the affine shape space.
pub const SHAPE_DIM: usize = 6;

/// The shape space of a template contour.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeSpace {
    spline: ClosedBSpline,
    reference: (f64, f64),
    x_bar: Vec<f64>,
    y_bar: Vec<f64>,
    s: DMatrix<f64>,
    h: DMatrix<f64>,
    w: DMatrix<f64>,
    m: DMatrix<f64>,
    k: DMatrix<f64>,
    template_area: f64,
}

impl ShapeSpace {
    /// The shape space of the closed uniform B-spline of degree `degree` with the template
    /// control points `(x[i], y[i])`. Errors: lengths differ, non-finite values, too few
    /// points for the degree, a degenerate template (collinear: W' H W singular).
    pub fn new(x: &[f64], y: &[f64], degree: usize) -> Result<Self> {
        if x.len() != y.len() {
            return Err(Error::Dimension {
                what: "template control points",
                expected: format!("{} y values", x.len()),
                got: format!("{}", y.len()),
            });
        }
        finite_vector(&DVector::from_column_slice(x), "template control points")?;
        finite_vector(&DVector::from_column_slice(y), "template control points")?;
        let spline = ClosedBSpline::new(degree, x.len())?;
        let n = x.len();
        let cx = x.iter().sum::<f64>() / n as f64;
        let cy = y.iter().sum::<f64>() / n as f64;
        let x_bar: Vec<f64> = x.iter().map(|v| v - cx).collect();
        let y_bar: Vec<f64> = y.iter().map(|v| v - cy).collect();
        let s = spline.area_matrix();
        let h = spline.metric();
        let mut w = DMatrix::zeros(2 * n, SHAPE_DIM);
        for i in 0..n {
            w[(i, 0)] = 1.0;
            w[(i, 2)] = x_bar[i];
            w[(i, 5)] = y_bar[i];
            w[(n + i, 1)] = 1.0;
            w[(n + i, 3)] = y_bar[i];
            w[(n + i, 4)] = x_bar[i];
        }
        // M = (W' H2 W)^-1 W' H2, H2 = diag(H, H) (the metric on [X; Y]).
        let mut h2 = DMatrix::zeros(2 * n, 2 * n);
        h2.view_mut((0, 0), (n, n)).copy_from(&h);
        h2.view_mut((n, n), (n, n)).copy_from(&h);
        let wth = w.transpose() * &h2;
        let gram = &wth * &w;
        let scale = gram.amax();
        let inv = (&gram / scale)
            .try_inverse()
            .filter(|inv| {
                let e = (inv * (&gram / scale)) - DMatrix::identity(SHAPE_DIM, SHAPE_DIM);
                e.amax() < 1e-8 && inv.iter().all(|v| v.is_finite())
            })
            .ok_or(Error::Singular {
                what: "shape-space metric W' H W (degenerate, e.g. collinear, template)",
            })?
            / scale;
        let m = inv * wth;
        let wx = w.rows(0, n).clone_owned();
        let wy = w.rows(n, n).clone_owned();
        let mut k = wx.transpose() * &s * wy;
        for i in 0..SHAPE_DIM {
            k[(i, i)] = 0.0; // exactly zero in exact arithmetic (see the module doc)
            for t in 0..2 {
                k[(i, t)] = 0.0;
                k[(t, i)] = 0.0;
            }
        }
        let xv = DVector::from_column_slice(&x_bar);
        let yv = DVector::from_column_slice(&y_bar);
        let template_area = xv.dot(&(&s * yv));
        Ok(ShapeSpace {
            spline,
            reference: (cx, cy),
            x_bar,
            y_bar,
            s,
            h,
            w,
            m,
            k,
            template_area,
        })
    }

    /// The B-spline basis.
    pub fn spline(&self) -> &ClosedBSpline {
        &self.spline
    }
    /// Number of control points m.
    pub fn count(&self) -> usize {
        self.x_bar.len()
    }
    /// The reference point (c_x, c_y) (mean of the template control points).
    pub fn reference(&self) -> (f64, f64) {
        self.reference
    }
    /// The area matrix S (6.17).
    pub fn area_matrix(&self) -> &DMatrix<f64> {
        &self.s
    }
    /// The B-spline metric H.
    pub fn metric(&self) -> &DMatrix<f64> {
        &self.h
    }
    /// The shape matrix W (2m x 6).
    pub fn w(&self) -> &DMatrix<f64> {
        &self.w
    }
    /// The H-weighted pseudo-inverse M = (W' H W)^-1 W' H (6 x 2m).
    pub fn pseudo_inverse(&self) -> &DMatrix<f64> {
        &self.m
    }
    /// The area form K = Wx' S Wy (6 x 6): A(Q) = Q' K Q (6.20).
    pub fn area_form(&self) -> &DMatrix<f64> {
        &self.k
    }
    /// Signed area of the template (positive for a counter-clockwise contour, y up).
    pub fn template_area(&self) -> f64 {
        self.template_area
    }

    /// Control points (X, Y) (absolute coordinates) of the shape Q.
    pub fn control_points(&self, q: &[f64; SHAPE_DIM]) -> (Vec<f64>, Vec<f64>) {
        let (cx, cy) = self.reference;
        self.x_bar
            .iter()
            .zip(&self.y_bar)
            .map(|(xb, yb)| {
                (
                    cx + q[0] + q[2] * xb + q[5] * yb,
                    cy + q[1] + q[3] * yb + q[4] * xb,
                )
            })
            .unzip()
    }

    /// Q = M ([X; Y] - [c_x; c_y]): the shape of the control points (X, Y) (exact for points
    /// in the shape space, the H-weighted least-squares projection otherwise).
    pub fn shape_of(&self, x: &[f64], y: &[f64]) -> Result<[f64; SHAPE_DIM]> {
        let n = self.count();
        if x.len() != n || y.len() != n {
            return Err(Error::Dimension {
                what: "control points",
                expected: format!("{n} points"),
                got: format!("{} x, {} y", x.len(), y.len()),
            });
        }
        let (cx, cy) = self.reference;
        let mut v = DVector::zeros(2 * n);
        for i in 0..n {
            v[i] = x[i] - cx;
            v[n + i] = y[i] - cy;
        }
        finite_vector(&v, "control points")?;
        let q = &self.m * v;
        Ok([q[0], q[1], q[2], q[3], q[4], q[5]])
    }

    /// A(Q) = Q' K Q (6.20).
    pub fn area(&self, q: &[f64; SHAPE_DIM]) -> f64 {
        quad(&self.k, q, q)
    }

    /// dA/dt = Q' (K + K') Q_dot (6.21).
    pub fn area_rate(&self, q: &[f64; SHAPE_DIM], q_dot: &[f64; SHAPE_DIM]) -> f64 {
        quad(&self.k, q, q_dot) + quad(&self.k, q_dot, q)
    }

    /// The image scale of Q relative to the template: sqrt(det L) with
    /// L = [[Q3, Q6], [Q5, Q4]] (the area ratio A(Q) / A(Q0) is det L); and its time
    /// derivative for the rate Q_dot. `None` when det L <= 0 (a degenerate or flipped shape).
    pub fn scale_and_rate(q: &[f64; SHAPE_DIM], q_dot: &[f64; SHAPE_DIM]) -> Option<(f64, f64)> {
        let det = q[2] * q[3] - q[4] * q[5];
        if det.is_nan() || det <= 0.0 {
            return None;
        }
        let s = det.sqrt();
        let d_det = q_dot[2] * q[3] + q[2] * q_dot[3] - q_dot[4] * q[5] - q[4] * q_dot[5];
        Some((s, d_det / (2.0 * s)))
    }

    /// Measurement rows of the curve point at parameter u (6.9): the point is
    /// (c_x, c_y) + (rx . Q, ry . Q) with rx = B(u)' Wx, ry = B(u)' Wy.
    pub fn point_rows(&self, u: f64) -> ([f64; SHAPE_DIM], [f64; SHAPE_DIM]) {
        self.rows_with(self.spline.basis(u))
    }

    /// Rows of the tangent dc/du at u: dc/du = (rx . Q, ry . Q) with rx = B'(u)' Wx, ry =
    /// B'(u)' Wy (translation entries 0: the basis derivatives sum to zero).
    pub fn tangent_rows(&self, u: f64) -> ([f64; SHAPE_DIM], [f64; SHAPE_DIM]) {
        let (mut rx, mut ry) = self.rows_with(self.spline.basis_derivative(u));
        (rx[0], ry[1]) = (0.0, 0.0);
        (rx, ry)
    }

    fn rows_with(
        &self,
        (i0, w): (usize, [f64; super::bspline::MAX_DEGREE + 1]),
    ) -> ([f64; SHAPE_DIM], [f64; SHAPE_DIM]) {
        let n = self.count();
        let (mut bx, mut by) = (0.0, 0.0);
        for (k, wk) in w.iter().enumerate().take(self.spline.degree() + 1) {
            let i = (i0 + k) % n;
            bx += wk * self.x_bar[i];
            by += wk * self.y_bar[i];
        }
        (
            [1.0, 0.0, bx, 0.0, 0.0, by], // x = c_x + t_x + Q3 bx + Q6 by
            [0.0, 1.0, 0.0, by, bx, 0.0], // y = c_y + t_y + Q4 by + Q5 bx
        )
    }

    /// The curve point and its unit normal at u for shape Q: ((x, y), (nx, ny)) with n the
    /// tangent rotated by -90 degrees (outward for a counter-clockwise contour with y up).
    /// `None` where the tangent vanishes or u is not finite.
    pub fn point_and_normal(
        &self,
        q: &[f64; SHAPE_DIM],
        u: f64,
    ) -> Option<((f64, f64), (f64, f64))> {
        let (x, y) = self.control_points(q);
        let p = self.spline.point(&x, &y, u).ok()?;
        let (tx, ty) = self.spline.tangent(&x, &y, u).ok()?;
        let len = tx.hypot(ty);
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        Some((p, (ty / len, -tx / len)))
    }
}

/// a' K b for a 6 x 6 K.
fn quad(k: &DMatrix<f64>, a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..SHAPE_DIM {
        for j in 0..SHAPE_DIM {
            s += a[i] * k[(i, j)] * b[j];
        }
    }
    s
}
