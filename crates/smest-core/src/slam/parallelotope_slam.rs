//! Parallelotope SM-SLAM (SPEC 5.2, Table 4.2): the set operations on [`Parallelogram`].
//! This file is the default, tighter method ([`super::SlamMethod::Tight`]); the table taken
//! literally is [`super::SlamMethod::Table42`] (`table42.rs`, from `sum` and
//! `intersect_in_place` below).
//!
//! 1. `P_p(k|k-1) = P{P_p + u + G diag(eps_w) B_inf}` by Theorem 3.1.
//! 2. `P_p(k|k) = P{P_p(k|k-1) ∩ (P_li + M_R^i)}` for each seen landmark in turn.
//! 3. `P_li(k|k) = P{P_li(k|k-1) ∩ (P_p(k|k) + M_L^i)}`; at a first sighting
//!    `P{P_p(k|k) + P{M_L^i}}` (Proposition 4.3 then Theorem 3.1), cut as below.
//!
//! The intersections (Theorem 2.6) use strips that contain the *exact* sum `P + M` of a
//! parallelogram and an annular sector (support of P plus the exact support of the sector,
//! [`crate::sector::SectorSupport`]) instead of the two strips of `P{P + P{M}}`: nothing is
//! lost to the rectangle of Proposition 4.3 or to the minimum-area sum, and the strips can be
//! taken in any direction (the faces of the set, the bearing and its normal, the faces of
//! `P`). The smaller of that set and of the box method's step `B{set} ∩ B{P + M}` (cut by the
//! same strips) is kept. Every result contains the exact set.

use nalgebra::{Matrix2, Vector2};

use super::set::SlamSet;
use crate::rounding::gamma;
use crate::sector::SectorSupport;
use crate::{AnnularSector, Box2, Error, Parallelogram, Result, Shape};

/// Parallelotope SM-SLAM (Table 4.2).
pub type ParallelotopeSlam = super::Slam<Parallelogram>;

/// `v / |v|`, or `None` when `v` is zero or not finite.
fn unit(v: Vector2<f64>) -> Option<Vector2<f64>> {
    let n = v.norm();
    (n > 0.0 && n.is_finite()).then(|| v / n)
}

/// Two unit strip directions enclosing `p`: the directions of the rows of its strip form (its
/// faces) when it carries one, otherwise (a segment or a point) the normal and the direction
/// of its longest generator, or the axes. Sound whatever the directions: the widths are
/// computed from them. The rows are normalized: for a tiny set (an exact start pose, widths
/// near the smallest normal) they are about `1 / width`, and the strips of `base + M` in such
/// a direction would overflow although the set itself is perfectly representable.
fn strip_directions(p: &Parallelogram) -> [Vector2<f64>; 2] {
    if let Some(s) = p.carried_strip_form() {
        if let (Some(a), Some(b)) = (unit(s.row(0).transpose()), unit(s.row(1).transpose())) {
            return [a, b];
        }
    }
    let t = p.generators();
    let (c0, c1) = (t.column(0).into_owned(), t.column(1).into_owned());
    let long = if c0.norm() >= c1.norm() { c0 } else { c1 };
    let len = long.norm();
    if len > 0.0 && len.is_finite() {
        let u = long / len;
        [Vector2::new(-u.y, u.x), u]
    } else {
        [Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0)]
    }
}

/// Theorem 3.1 directly on the generators (`planar::sum_generators`): the same result as
/// [`sum_parallelograms`] without the general time-update path (no identity products, one
/// strip-form inversion). The x-space rounding bound (the theorem's own and the center sum's)
/// is absorbed exactly as every kernel does.
fn planar_sum(a: &Parallelogram, b: &Parallelogram) -> Result<Parallelogram> {
    let (generators, e) = crate::sets::planar::sum_generators(&a.generators, &b.generators);
    let center = a.center + b.center;
    let err = Vector2::new(
        e[0] + gamma(2) * (a.center.x.abs() + b.center.x.abs()),
        e[1] + gamma(2) * (a.center.y.abs() + b.center.y.abs()),
    );
    if !(center.x.is_finite() && center.y.is_finite()) {
        return Err(Error::Overflow {
            what: "parallelogram sum",
        });
    }
    let strips = crate::linalg::invert(&generators);
    Parallelogram {
        center,
        generators,
        strips,
    }
    .finish(err)
}

/// `|d . x - value| <= width` containing `p`: value `d . c`, width `sum_j |d . t_j|`, rounded
/// outward.
fn enclosing_strip(p: &Parallelogram, d: &Vector2<f64>) -> (f64, f64) {
    let (c, t) = (p.center(), p.generators());
    let value = d.dot(c);
    let mag = (d.x * c.x).abs() + (d.y * c.y).abs();
    let mut width = 0.0;
    let mut wmag = 0.0;
    for j in 0..2 {
        let (a, b) = (d.x * t[(0, j)], d.y * t[(1, j)]);
        width += (a + b).abs();
        wmag += a.abs() + b.abs();
    }
    (
        value,
        width * (1.0 + gamma(4)) + gamma(4) * (wmag + mag + value.abs()),
    )
}

/// A strip `|d . x - value| <= width` containing `base + M` exactly in the direction `d`
/// (`M = M_L`, or `M_R = -M_L` when `robot_side`): the support of the parallelogram plus the
/// exact support of the annular sector ([`SectorSupport::interval`]), rounded outward. Unlike
/// the strips of `P{base + P{M}}` (Proposition 4.3 then Theorem 3.1), nothing is lost to the
/// rectangle around the sector or to the minimum-area sum.
fn exact_sum_strip(
    base: &Parallelogram,
    sector: &SectorSupport,
    d: &Vector2<f64>,
    robot_side: bool,
) -> (f64, f64) {
    let (value, width) = enclosing_strip(base, d);
    let (lo, hi) = sector.interval(d);
    let (lo, hi) = if robot_side { (-hi, -lo) } else { (lo, hi) };
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let y = value + mid;
    let e = width + half;
    (
        y,
        e + gamma(4) * (value.abs() + mid.abs() + width + half.abs()),
    )
}

/// Whether `p` lies inside the strip `|d . x - value| <= width`, judged by its outward-rounded
/// support in `d` ([`enclosing_strip`]). Then `p ∩ strip = p` and Theorem 2.6 could only keep
/// `p` and round it outward: the cut is skipped. Skipping a cut is sound whatever this test
/// says (the set contains its intersection with the strip); the test only keeps the skipped
/// cuts to those that cannot shrink the set. About 20 flops against a Theorem 2.6 step's 400
/// instructions.
fn inside_strip(p: &Parallelogram, d: &Vector2<f64>, value: f64, width: f64) -> bool {
    let (c, w) = enclosing_strip(p, d);
    (c - value).abs() + w <= width
}

/// One Theorem 2.6 step of a deferred sequence (`Parallelotope::intersect_slab_pending`: its
/// rounding bound joins `seq.pending`, absorbed once by [`Cuts::finish`]), unless `set`
/// already lies inside the strip ([`inside_strip`]: nothing to cut; skipping is sound whatever
/// the pending bound, the truth staying in `set + B(0, pending)`).
fn cut(
    set: &mut Parallelogram,
    d: &Vector2<f64>,
    value: f64,
    width: f64,
    seq: &mut Cuts,
) -> Result<()> {
    if inside_strip(set, d, value, width) {
        return Ok(());
    }
    seq.applied = true;
    set.intersect_slab_pending(d.as_slice(), value, width, &mut seq.pending)
}

/// The carried rounding bound of one candidate's cuts: one certified absorption per candidate
/// instead of one per strip (none when no strip cut).
#[derive(Default)]
struct Cuts {
    pending: [f64; 2],
    applied: bool,
}

impl Cuts {
    /// Absorb the carried bound into `set` (certified), if any strip was applied.
    fn finish(mut self, set: &mut Parallelogram) -> Result<()> {
        if self.applied {
            set.absorb_pending(&mut self.pending)?;
        }
        Ok(())
    }
}

/// `P{set ∩ (base + M)}`: the smaller (in area) of two candidates, both containing the exact
/// intersection (an implementation choice beyond Table 4.2, see README):
///
/// 1. `set` cut by Theorem 2.6 with the exact strips of `base + M` ([`exact_sum_strip`]) in
///    the directions of the faces of `set`, of the bearing and its normal, and of the faces
///    of `base`;
/// 2. the exact box intersection `B{set} ∩ B{base + M}` (the box method's step: the exact
///    axis strips of `base + M` are `B{base} + B{M}`), cut by the faces of `set` and the same
///    oblique strips; only when the axis strips cut `B{set}` (otherwise it starts from
///    `B{set}` and is cut by the same strips as candidate 1, which starts from `set`).
///
/// Each strip contains `base + M` (resp. `set`) and Theorem 2.6 never enlarges a set, so the
/// result contains `set ∩ (base + M)`; a strip that `set` already lies in is not applied
/// ([`cut`]). The cuts of a candidate form one deferred sequence (their rounding carried and
/// absorbed once, certified). Cost: 8 exact strips (cos/sin-free support evaluations), at
/// most 14 Theorem 2.6 steps (in steady state few: most strips of a well-known map do not
/// cut) and at most two 2 x 2 certificates.
fn intersect_exact_sum(
    set: &mut Parallelogram,
    base: &Parallelogram,
    sector: &SectorSupport,
    robot_side: bool,
) -> Result<()> {
    let u = sector.direction();
    let [a0, a1] = strip_directions(set);
    let [b0, b1] = strip_directions(base);
    let dirs = [
        a0,
        a1,
        u,
        Vector2::new(-u.y, u.x),
        b0,
        b1,
        Vector2::new(1.0, 0.0),
        Vector2::new(0.0, 1.0),
    ];
    let mut strips = [(0.0, 0.0); 8];
    for (s, d) in strips.iter_mut().zip(&dirs) {
        *s = exact_sum_strip(base, sector, d, robot_side);
        if !(s.0.is_finite() && s.1.is_finite()) {
            return Err(Error::Overflow {
                what: "parallelogram intersection",
            });
        }
    }
    // Candidate 1: the set cut by the six oblique strips (the axis strips add nothing
    // measurable here: they serve candidate 2).
    let mut out = set.clone();
    let mut seq = Cuts::default();
    for (d, &(value, width)) in dirs.iter().zip(&strips).take(6) {
        cut(&mut out, d, value, width, &mut seq)?;
    }
    seq.finish(&mut out)?;
    // Candidate 2: the exact box intersection B{set} ∩ B{base + M} (the box method's step,
    // the axis strips being exact), cut by the set's own faces and the other strips.
    let (x, y) = (strips[6], strips[7]);
    let sb = set.bounding_box();
    let (sc, sh) = (sb.center(), sb.half_widths());
    let box_cuts = (sc.x - x.0).abs() + sh.x > x.1 || (sc.y - y.0).abs() + sh.y > y.1;
    if box_cuts {
        let cb = Box2::from_parts(Vector2::new(x.0, y.0), Vector2::new(x.1, y.1));
        let mut alt = Parallelogram::from_box(&sb.intersect(&cb)?);
        let mut seq = Cuts::default();
        for d in [a0, a1] {
            let (value, width) = enclosing_strip(set, &d);
            cut(&mut alt, &d, value, width, &mut seq)?;
        }
        for (d, &(value, width)) in dirs.iter().zip(&strips).take(6) {
            cut(&mut alt, d, value, width, &mut seq)?;
        }
        seq.finish(&mut alt)?;
        if alt.volume() < out.volume() {
            out = alt;
        }
    }
    *set = out;
    Ok(())
}

impl SlamSet for Parallelogram {
    const SHAPE: Shape = Shape::Parallelotope;
    const STRIDE: usize = 11;
    type Offset = SectorSupport;

    fn prepare(s: &AnnularSector) -> SectorSupport {
        s.support()
    }

    fn prepare_with(s: &AnnularSector, half: (f64, f64)) -> SectorSupport {
        s.support_with(half)
    }

    fn point(p: &Vector2<f64>) -> Result<Self> {
        Parallelogram::new(*p, Matrix2::zeros())
    }

    fn from_box(b: &Box2) -> Self {
        Parallelogram::from_box(b)
    }

    fn from_parallelogram(p: &Parallelogram) -> Self {
        p.clone()
    }

    fn add_box(&self, b: &Box2) -> Result<Self> {
        planar_sum(self, &Parallelogram::from_box(b))
    }

    fn add_parallelogram(&self, p: &Parallelogram) -> Result<Self> {
        planar_sum(self, p)
    }

    fn landmark_offset(s: &AnnularSector) -> Self {
        s.landmark_offset_parallelogram()
    }

    fn offset_set(offset: &SectorSupport) -> Self {
        offset.sector().landmark_offset_parallelogram()
    }

    fn reflected(&self) -> Self {
        // -P(T, c) = P(T, -c): same generators, same strip form.
        let mut out = self.clone();
        out.center = -out.center;
        out
    }

    fn sum(&self, other: &Self) -> Result<Self> {
        planar_sum(self, other)
    }

    fn intersect_in_place(&mut self, other: &Self) -> Result<()> {
        // Both strips in one deferred sequence (one certified absorption).
        let mut out = self.clone();
        let mut pending = [0.0; 2];
        for d in strip_directions(other) {
            let (value, width) = enclosing_strip(other, &d);
            if !(value.is_finite() && width.is_finite()) {
                return Err(Error::Overflow {
                    what: "parallelogram intersection",
                });
            }
            out.intersect_slab_pending(d.as_slice(), value, width, &mut pending)?;
        }
        out.absorb_pending(&mut pending)?;
        *self = out;
        Ok(())
    }

    fn intersect_sum(
        &mut self,
        base: &Self,
        offset: &SectorSupport,
        robot_side: bool,
    ) -> Result<()> {
        intersect_exact_sum(self, base, offset, robot_side)
    }

    fn enclose_sum(base: &Self, offset: &SectorSupport) -> Result<Self> {
        // Proposition 4.3 then Theorem 3.1, cut by the exact strips.
        let rect = offset.sector().landmark_offset_parallelogram();
        let mut c = planar_sum(base, &rect)?;
        intersect_exact_sum(&mut c, base, offset, false)?;
        Ok(c)
    }

    fn area(&self) -> f64 {
        self.volume()
    }

    fn bounding_box(&self) -> Box2 {
        Parallelogram::bounding_box(self)
    }

    fn center(&self) -> Vector2<f64> {
        *self.center()
    }

    fn generators(&self) -> Matrix2<f64> {
        *Parallelogram::generators(self)
    }

    fn contains_point(&self, p: &Vector2<f64>) -> bool {
        self.contains(p)
    }

    fn write_row(&self, out: &mut [f64]) {
        out[0] = self.center()[0];
        out[1] = self.center()[1];
        out[2..6].copy_from_slice(self.generators().as_slice());
        match self.carried_strip_form() {
            Some(s) => {
                out[6] = 1.0;
                out[7..11].copy_from_slice(s.as_slice());
            }
            None => {
                out[6] = 0.0;
                out[7..11].fill(0.0);
            }
        }
    }

    fn read_row(row: &[f64]) -> Result<Self> {
        super::box_slam::row_length::<Self>(row, "parallelogram checkpoint row")?;
        let strips = if row[6] == 1.0 {
            Some(Matrix2::from_column_slice(&row[7..11]))
        } else if row[6] == 0.0 {
            None
        } else {
            return Err(Error::Invalid(
                "parallelogram checkpoint row: the strip-form flag must be 0 or 1".into(),
            ));
        };
        Parallelogram::from_checkpoint(
            Vector2::new(row[0], row[1]),
            Matrix2::from_column_slice(&row[2..6]),
            strips,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform values in [-1, 1] on a 1e-4 grid (xorshift, seeded).
    fn uniform(mut x: u64) -> impl FnMut() -> f64 {
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 20_001) as f64 / 10_000.0 - 1.0
        }
    }

    /// The direct Theorem 3.1 sum contains every vertex sum and matches the general path's area.
    #[test]
    fn planar_sum_contains_the_sum() {
        let mut next = uniform(0x1234_5678);
        for case in 0..500 {
            let mut g = || Matrix2::new(next(), next(), next(), next());
            let (ta, tb) = (g(), if case % 7 == 0 { Matrix2::zeros() } else { g() });
            let a = Parallelogram::new(Vector2::new(next(), next()) * 10.0, ta).unwrap();
            let b = Parallelogram::new(Vector2::new(next(), next()), tb).unwrap();
            let s = planar_sum(&a, &b).unwrap();
            let r = crate::sum_parallelograms(&a, &b).unwrap();
            for va in a.vertices().unwrap() {
                for vb in b.vertices().unwrap() {
                    assert!(s.contains(&(va + vb)), "case {case}");
                }
            }
            assert!((s.volume() - r.volume()).abs() <= 1e-9 * (1.0 + r.volume()));
        }
    }

    /// The intersection with the exact sum (the candidates' cuts as deferred sequences, one
    /// certified absorption each) contains every point of `set ∩ (base + M)`, and of
    /// `set ∩ (base - M)` on the robot side: points b + m (b a vertex or the center of base,
    /// m a dense sample of the sector, its boundary included) kept when `set` contains them.
    #[test]
    fn exact_sum_intersection_contains_the_intersection() {
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let mut kept = 0usize;
        for case in 0..300 {
            let far = if case % 3 == 0 { 1e4 } else { 1.0 };
            let base = Parallelogram::new(
                Vector2::new(next(), next()) * far,
                Matrix2::new(next(), next(), next(), next()) * 0.3,
            )
            .unwrap();
            let range = 1.0 + 4.0 * next().abs();
            let sector = AnnularSector::new(
                range,
                0.01 + 0.1 * next().abs(),
                3.0 * next(),
                0.01 + 0.2 * next().abs(),
            )
            .unwrap();
            let robot_side = case % 2 == 1;
            let sign = if robot_side { -1.0 } else { 1.0 };
            // A set around part of base +- M: the enclosing parallelogram, shifted and shrunk.
            let rect = sector.landmark_offset_parallelogram();
            let rect = if robot_side { rect.reflected() } else { rect };
            let mut set = planar_sum(&base, &rect).unwrap();
            set.center += Vector2::new(next(), next()) * 0.5;
            set.generators *= 0.4 + 0.6 * next().abs();
            set.strips = crate::linalg::invert(&set.generators);
            let mut out = set.clone();
            match out.intersect_sum(&base, &sector.support(), robot_side) {
                Ok(()) => {}
                Err(Error::Empty { .. }) => continue,
                Err(e) => panic!("case {case}: {e:?}"),
            }
            let mut bs = base.vertices().unwrap();
            bs.push(*base.center());
            let (r0, r1) = (sector.inner_radius(), sector.outer_radius());
            let (t, h) = (sector.bearing(), sector.half_angle());
            for b in &bs {
                for i in 0..=8 {
                    let r = r0 + (r1 - r0) * i as f64 / 8.0;
                    for j in 0..=16 {
                        let a = t - h + 2.0 * h * j as f64 / 16.0;
                        let p = b + sign * Vector2::new(r * a.cos(), r * a.sin());
                        if set.contains(&p) {
                            kept += 1;
                            assert!(out.contains(&p), "case {case}: {p:?} lost");
                        }
                    }
                }
            }
        }
        assert!(kept > 10_000, "only {kept} points inside the sets");
    }
}
