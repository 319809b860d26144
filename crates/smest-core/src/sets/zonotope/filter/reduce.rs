//! Order reduction into a parallelotope part: the first n generators T of the zonotope are a
//! parallelotope P(T, 0) that absorbs, by Theorem 2.5 (one generator at a time, the
//! minimum-volume choice among its candidates), the generators that do not fit, and the
//! pending rounding bound (the x-space absorption of [`crate::rounding`]). Before each
//! reduction the first n generators are re-chosen as a well-conditioned frame (pivoted
//! Gram-Schmidt: a permutation, the set is unchanged), as the PCA/Scott-type reductions pick
//! their parallelotope from the set rather than keeping a fixed one.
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
use crate::{Error, Parallelotope};

/// From this dimension on the scores are one blocked gemm (matrixmultiply), below it a plain
/// column loop (the gemm's packing costs more than the product at small n).
const GEMM_FROM: usize = 16;

impl ZonoWork {
    /// Move into the first n slots the generators of a well-conditioned frame: greedy
    /// column-pivoted Gram-Schmidt (the generator with the largest component orthogonal to
    /// those already chosen, n times). A permutation of the generators: the set is unchanged.
    ///
    /// Why: the strip step shears every generator into the hyperplane d'x = 0 but one, so the
    /// first n generators (the previous frame) can become (nearly) dependent, and absorbing
    /// the others into that flat parallelotope by Theorem 2.5 made the interval hull jump by
    /// 100x for one step (measured on E10, n = 2, m = 1). Cost O(n^2 r).
    fn choose_frame(&mut self) {
        let (n, r) = (self.n, self.r);
        let mut resid = std::mem::take(&mut self.frame.resid);
        let mut norms = std::mem::take(&mut self.frame.norms);
        let mut order = std::mem::take(&mut self.frame.order);
        let mut q = std::mem::take(&mut self.frame.q);
        resid.clear();
        resid.extend_from_slice(&self.g[..n * r]);
        norms.clear();
        norms.extend(
            resid
                .chunks_exact(n)
                .map(|c| c.iter().map(|v| v * v).sum::<f64>()),
        );
        order.clear();
        order.extend(0..r);
        q.clear();
        q.resize(n, 0.0);
        for k in 0..n {
            let best = (k..r)
                .max_by(|&i, &j| norms[order[i]].total_cmp(&norms[order[j]]).then(j.cmp(&i)))
                .unwrap_or(k);
            order.swap(k, best);
            let p = order[k];
            let nrm = norms[p].sqrt();
            if nrm == 0.0 || !nrm.is_finite() {
                break;
            }
            if k + 1 == n {
                break; // the last pivot is chosen: no residual is read again
            }
            q.iter_mut()
                .zip(&resid[p * n..(p + 1) * n])
                .for_each(|(qi, v)| *qi = v / nrm);
            for &j in &order[k + 1..] {
                let col = &mut resid[j * n..(j + 1) * n];
                let dot: f64 = col.iter().zip(&q).map(|(a, b)| a * b).sum();
                let mut nrm2 = 0.0;
                for (a, b) in col.iter_mut().zip(&q) {
                    *a -= dot * b;
                    nrm2 += *a * *a;
                }
                norms[j] = nrm2;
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
        };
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
        self.choose_frame();
        let t = DMatrix::from_column_slice(n, n, &self.g[..n * n]);
        let mut p = Parallelotope::new(DVector::zeros(n), t)?;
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
        let p = p
            .finish(DVector::from_column_slice(&err))
            .map_err(|_| Error::Overflow { what: "zonotope" })?;
        err.iter_mut().for_each(|e| *e = 0.0);
        self.err = err;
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
