//! Order reduction into a parallelotope part: the first n generators T of the zonotope are a
//! parallelotope P(T, 0) that absorbs, by Theorem 2.5 (one generator at a time, the
//! minimum-volume choice among its candidates), the generators that do not fit, and the
//! pending rounding bound (the x-space absorption of [`crate::rounding`]). Before each
//! reduction the first n generators are re-chosen as a well-conditioned frame (pivoted
//! Gram-Schmidt: a permutation, the set is unchanged), as the PCA/Scott-type reductions pick
//! their parallelotope from the set rather than keeping a fixed one. The exception is the
//! reduction after the strips, which drops no generator and only absorbs the rounding bound:
//! it keeps the frame when the strip form carried through the strips passes its certificate
//! (the next time update re-chooses the frame anyway).
//!
//! This is the reduction of Girard ("Reachability of uncertain linear systems using
//! zonotopes", HSCC 2005: keep the largest generators, enclose the others in a parallelotope)
//! with the box replaced by an adapted parallelotope, as in the parallelotope-based methods
//! compared by Kopetzki, Schürmann and Althoff ("Methods for order reduction of zonotopes",
//! CDC 2017): the parallelotope follows the dynamics like the parallelotope filter's set,
//! where an axis-aligned box would suffer the wrapping effect (measured: the box filter
//! diverges on marginally stable systems with generic outputs).

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut, DVector};

use super::{FrameScratch, ZonoWork};
use crate::linalg::{approximate_inverse, invert_certified, InverseCertificate};
use crate::{Error, Parallelotope};

/// From this dimension on the scores are one blocked gemm (matrixmultiply), below it a plain
/// column loop (the gemm's packing costs more than the product at small n).
const GEMM_FROM: usize = 16;

/// Smallest pivot residual over the first pivot (of the frame choice) above which the
/// reduction dropping generators takes an uncertified inverse of the frame. Only a choice of
/// path, not a bound: such a frame's computed inverse has a residual far below the
/// certificate's tolerance (condition about 1e4, residual about n u 1e4), and the strip form
/// is certified before the rounding absorption uses it whatever the path.
const FRAME_WELL_CONDITIONED: f64 = 1e-4;

impl ZonoWork {
    /// Move into the first n slots the generators of a well-conditioned frame: greedy
    /// column-pivoted Gram-Schmidt (the generator with the largest component orthogonal to
    /// those already chosen, n times). A permutation of the generators: the set is unchanged.
    ///
    /// Why: the strip step shears every generator into the hyperplane d'x = 0 but one, so the
    /// first n generators (the previous frame) can become (nearly) dependent, and absorbing
    /// the others into that flat parallelotope by Theorem 2.5 made the interval hull jump by
    /// 100x for one step (measured on E10, n = 2, m = 1). Cost O(n^2 r).
    ///
    /// Returns the ratio of the smallest pivot residual norm to the first (0 when a pivot
    /// vanished): a cheap, uncertified indication of how well conditioned the frame is.
    fn choose_frame(&mut self) -> f64 {
        let (n, r) = (self.n, self.r);
        let (mut first, mut smallest) = (0.0f64, 0.0f64);
        let mut resid = std::mem::take(&mut self.frame.resid);
        let mut norms = std::mem::take(&mut self.frame.norms);
        let mut order = std::mem::take(&mut self.frame.order);
        let mut q = std::mem::take(&mut self.frame.q);
        let mut dots = std::mem::take(&mut self.frame.dots);
        // The residuals row by row (row i holds coordinate i of every column, slot j being
        // generator order[j]): the updates run along rows, across columns, which vectorises,
        // while each column's sums keep the order of a column loop (i ascending), so the
        // pivots are the same bit for bit.
        resid.clear();
        resid.resize(n * r, 0.0);
        for (j, col) in self.g[..n * r].chunks_exact(n).enumerate() {
            for (i, v) in col.iter().enumerate() {
                resid[i * r + j] = *v;
            }
        }
        norms.clear();
        norms.resize(r, 0.0);
        for row in resid.chunks_exact(r) {
            for (s, v) in norms.iter_mut().zip(row) {
                *s += v * v;
            }
        }
        order.clear();
        order.extend(0..r);
        q.clear();
        q.resize(n, 0.0);
        dots.clear();
        dots.resize(r, 0.0);
        for k in 0..n {
            // Slot norms: the first largest among the unchosen slots.
            let best = (k..r)
                .max_by(|&i, &j| norms[i].total_cmp(&norms[j]).then(j.cmp(&i)))
                .unwrap_or(k);
            if best != k {
                order.swap(k, best);
                norms.swap(k, best);
                for row in resid.chunks_exact_mut(r) {
                    row.swap(k, best);
                }
            }
            let nrm = norms[k].sqrt();
            if nrm == 0.0 || !nrm.is_finite() {
                smallest = 0.0;
                break;
            }
            if k == 0 {
                (first, smallest) = (nrm, nrm);
            }
            smallest = smallest.min(nrm);
            if k + 1 == n {
                break; // the last pivot is chosen: no residual is read again
            }
            for (qi, row) in q.iter_mut().zip(resid.chunks_exact(r)) {
                *qi = row[k] / nrm;
            }
            let rest = k + 1..r;
            let dot = &mut dots[rest.clone()];
            dot.fill(0.0);
            for (row, qi) in resid.chunks_exact(r).zip(&q) {
                for (d, v) in dot.iter_mut().zip(&row[rest.clone()]) {
                    *d += v * qi;
                }
            }
            let nrm2 = &mut norms[rest.clone()];
            nrm2.fill(0.0);
            for (row, qi) in resid.chunks_exact_mut(r).zip(&q) {
                for ((a, d), s) in row[rest.clone()]
                    .iter_mut()
                    .zip(dot.iter())
                    .zip(nrm2.iter_mut())
                {
                    *a -= d * qi;
                    *s += *a * *a;
                }
            }
        }
        let unchanged = order[..n].iter().enumerate().all(|(k, &p)| k == p);
        if !unchanged {
            // Chosen frame first, the others after it in their previous order (`norms` is
            // reused as the chosen flags: 0 chosen, 1 not).
            norms.iter_mut().for_each(|v| *v = 1.0);
            order[..n].iter().for_each(|&p| norms[p] = 0.0);
            let mut out = std::mem::take(&mut self.tmp);
            out.clear();
            for &p in &order[..n] {
                out.extend_from_slice(&self.g[p * n..(p + 1) * n]);
            }
            for p in (0..r).filter(|&p| norms[p] != 0.0) {
                out.extend_from_slice(&self.g[p * n..(p + 1) * n]);
            }
            self.tmp = std::mem::replace(&mut self.g, out);
        }
        self.frame = FrameScratch {
            resid,
            norms,
            order,
            q,
            dots,
        };
        if first > 0.0 {
            smallest / first
        } else {
            0.0
        }
    }

    /// `self.score[j] = (|T^-1 g_{n+j}|_1, j)` for the free generators, `inv` = T^-1 (n x n,
    /// column-major), by one product T^-1 G_free (blocked gemm for large n). Cost O(n^2 r).
    fn score_by_inverse(&mut self, inv: &DMatrix<f64>) {
        let (n, r) = (self.n, self.r);
        let free = r - n;
        let mut prod = std::mem::take(&mut self.tmp);
        prod.clear();
        prod.resize(n * free, 0.0);
        let gf = &self.g[n * n..n * r];
        if n >= GEMM_FROM {
            let gv = DMatrixView::from_slice(gf, n, free);
            let mut out = DMatrixViewMut::from_slice(&mut prod, n, free);
            out.gemm(1.0, inv, &gv, 0.0);
        } else {
            let m = inv.as_slice();
            for (col, out) in gf.chunks_exact(n).zip(prod.chunks_exact_mut(n)) {
                for (mk, &x) in m.chunks_exact(n).zip(col) {
                    for (o, &v) in out.iter_mut().zip(mk) {
                        *o += v * x;
                    }
                }
            }
        }
        self.score.clear();
        self.score.extend(
            prod.chunks_exact(n)
                .enumerate()
                .map(|(j, v)| (v.iter().map(|x| x.abs()).sum::<f64>(), j)),
        );
        self.tmp = prod;
    }

    /// The reduction when no generator is dropped (only `B(0, err)` joins the parallelotope
    /// part, the first n generators T) and the strip form carried through the strips is
    /// certified for T: the same absorption by column scaling (`Parallelotope::finish`), with
    /// no new frame and no new inverse (O(n^3) for the certificate, against O(n^2 r) + two
    /// O(n^3) otherwise). `false`, nothing changed, when there is no carried form, its
    /// certificate fails, or a column would widen by more than 1e-9 relative (a nearly flat
    /// T; the caller then re-chooses the frame).
    pub(super) fn absorb_in_carried_frame(&mut self) -> bool {
        let n = self.n;
        if !self.inv_valid {
            return false;
        }
        self.inv_valid = false;
        let t = DMatrix::from_column_slice(n, n, &self.g[..n * n]);
        let Some(cert) = InverseCertificate::new(&self.inv, &t) else {
            return false;
        };
        let p = Parallelotope {
            center: DVector::zeros(n),
            generators: t,
            strips: Some(std::mem::take(&mut self.inv)),
        };
        let Ok(mut p) = p.finish_certified(DVector::from_column_slice(&self.err), &cert) else {
            return false;
        };
        let l1 = |c: &[f64]| c.iter().map(|v| v.abs()).sum::<f64>();
        let widened = p
            .generators()
            .as_slice()
            .chunks_exact(n)
            .zip(self.g.chunks_exact(n))
            .any(|(new, old)| l1(new) > l1(old) * (1.0 + 1e-9));
        if widened {
            return false;
        }
        self.g[..n * n].copy_from_slice(p.generators().as_slice());
        if let Some(inv) = p.strips.take() {
            self.inv = inv;
            self.inv_valid = true;
        }
        self.err.iter_mut().for_each(|e| *e = 0.0);
        true
    }

    /// Reduce `Z(c, G) ⊕ B(0, err)` to at most `cap` generators (`cap >= n`), containing it.
    ///
    /// Method: the free generators (all but the first n) are ranked by `|T^-1 g|_1`, their
    /// size in the frame of the parallelotope part (Girard's `|g|_1 - |g|_inf` when T is
    /// singular); the `cap - n` largest are kept, the others and `B(0, err)` are absorbed
    /// into P(T, 0) by Theorem 2.5. Each absorption contains its input, so the result contains
    /// the set. Cost O(n^2 r) plus one O(n^3) inversion.
    pub(crate) fn reduce(&mut self, cap: usize) -> crate::Result<()> {
        let n = self.n;
        debug_assert!(cap >= n && self.r >= n);
        let r = self.r;
        let free = r - n;
        let keep = cap - n;
        if free <= keep && self.err.iter().all(|e| *e == 0.0) {
            return Ok(());
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.g[..n * r]) || !finite(&self.c) || !finite(&self.err) {
            return Err(Error::Overflow { what: "zonotope" });
        }
        if free <= keep && self.absorb_in_carried_frame() {
            return Ok(());
        }
        let pivots = self.choose_frame();
        let t = DMatrix::from_column_slice(n, n, &self.g[..n * n]);
        // The strip form of P(T, 0) (T is finite: checked above). When generators will be
        // absorbed into a frame that pivoting found well conditioned, an uncertified inverse
        // serves (as in `Parallelotope::time_update`: the scores are a heuristic, Theorem 2.5
        // bounds the residual of the coordinates it takes from it, and `finish` certifies the
        // updated strip form before the rounding absorption relies on it); otherwise the
        // certified inverse decides whether T is degenerate, and its certificate serves the
        // rounding absorption as long as nothing is absorbed before it.
        let (strips, mut cert) = if free > keep && pivots >= FRAME_WELL_CONDITIONED {
            (approximate_inverse(&t), None)
        } else {
            invert_certified(&t).unzip()
        };
        let mut p = Parallelotope {
            center: DVector::zeros(n),
            generators: t,
            strips,
        };
        let mut is_kept = std::mem::take(&mut self.kept);
        is_kept.clear();
        is_kept.resize(free, true);
        if free > keep {
            match p.strips.as_ref() {
                Some(inv) => self.score_by_inverse(inv),
                None => {
                    self.score.clear();
                    for j in 0..free {
                        let col = &self.g[(n + j) * n..(n + j + 1) * n];
                        let (mut l1, mut linf) = (0.0f64, 0.0f64);
                        for x in col {
                            l1 += x.abs();
                            linf = linf.max(x.abs());
                        }
                        self.score.push((l1 - linf, j));
                    }
                }
            }
            let by_score =
                |x: &(f64, usize), y: &(f64, usize)| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1));
            if keep > 0 {
                self.score.select_nth_unstable_by(keep - 1, by_score);
            }
            for &(_, j) in &self.score[keep..] {
                is_kept[j] = false;
            }
        }
        let mut err = std::mem::take(&mut self.err);
        for j in 0..free {
            if !is_kept[j] {
                p.absorb_column_slice(&self.g[(n + j) * n..(n + j + 1) * n], &mut err);
                cert = None;
            }
        }
        if p.strips.is_none() {
            // Degenerate T: the x-space absorption of `finish` would miss the collapsed
            // directions, so the rounding box joins as n axis segments (Theorem 2.5 fills the
            // collapsed columns), leaving only their own, second-order, rounding to `finish`.
            let mut rest = vec![0.0; n];
            let mut axis = vec![0.0; n];
            for i in 0..n {
                if err[i] > 0.0 {
                    axis.fill(0.0);
                    axis[i] = err[i];
                    p.absorb_column_slice(&axis, &mut rest);
                }
            }
            err.copy_from_slice(&rest);
        }
        let err_x = DVector::from_column_slice(&err);
        let p = match &cert {
            Some(c) => p.finish_certified(err_x, c),
            None => p.finish(err_x),
        }
        .map_err(|_| Error::Overflow { what: "zonotope" })?;
        err.iter_mut().for_each(|e| *e = 0.0);
        self.err = err;
        match p.strips.as_ref() {
            Some(inv) => {
                self.inv.clone_from(inv);
                self.inv_valid = true;
            }
            None => self.inv_valid = false,
        }
        let mut out = std::mem::take(&mut self.tmp);
        out.clear();
        out.extend_from_slice(p.generators().as_slice());
        let mut count = n;
        for j in 0..free {
            if is_kept[j] {
                out.extend_from_slice(&self.g[(n + j) * n..(n + j + 1) * n]);
                count += 1;
            }
        }
        self.tmp = std::mem::replace(&mut self.g, out);
        self.r = count;
        self.kept = is_kept;
        Ok(())
    }
}
