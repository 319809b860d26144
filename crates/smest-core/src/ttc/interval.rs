//! A minimal interval arithmetic with outward rounding, for the remainder bounds of
//! [`super::remainder`]: every operation returns an interval containing the exact result of the
//! operation on any points of its operands (each computed end widened by two units of roundoff
//! of its magnitude, which covers the one rounding of +, -, *, /).

use crate::rounding::UNIT_ROUNDOFF;

/// A closed interval [lo, hi] (lo <= hi, finite unless stated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Iv {
    pub lo: f64,
    pub hi: f64,
}

/// One rounding step down.
pub(crate) fn down(x: f64) -> f64 {
    if x.is_finite() {
        x - 2.0 * UNIT_ROUNDOFF * x.abs() - f64::MIN_POSITIVE
    } else {
        x
    }
}

/// One rounding step up.
pub(crate) fn up(x: f64) -> f64 {
    if x.is_finite() {
        x + 2.0 * UNIT_ROUNDOFF * x.abs() + f64::MIN_POSITIVE
    } else {
        x
    }
}

impl Iv {
    /// [lo, hi] as given (the caller guarantees lo <= hi and the enclosure).
    pub fn new(lo: f64, hi: f64) -> Self {
        Iv { lo, hi }
    }
    /// The point x.
    pub fn point(x: f64) -> Self {
        Iv { lo: x, hi: x }
    }
    pub fn sub(self, o: Iv) -> Iv {
        Iv {
            lo: down(self.lo - o.hi),
            hi: up(self.hi - o.lo),
        }
    }
    pub fn mul(self, o: Iv) -> Iv {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        Iv {
            lo: down(p.iter().cloned().fold(f64::INFINITY, f64::min)),
            hi: up(p.iter().cloned().fold(f64::NEG_INFINITY, f64::max)),
        }
    }
    /// Division by an interval of positive numbers (o.lo > 0, checked by the caller).
    pub fn div_pos(self, o: Iv) -> Iv {
        let p = [
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ];
        Iv {
            lo: down(p.iter().cloned().fold(f64::INFINITY, f64::min)),
            hi: up(p.iter().cloned().fold(f64::NEG_INFINITY, f64::max)),
        }
    }
    pub fn scale(self, f: f64) -> Iv {
        self.mul(Iv::point(f))
    }
    /// The midpoint (a point of the interval).
    pub fn mid(self) -> f64 {
        let m = 0.5 * self.lo + 0.5 * self.hi;
        m.clamp(self.lo, self.hi)
    }
    /// max |x - m| over the interval, rounded up.
    pub fn dev(self, m: f64) -> f64 {
        up((self.hi - m).max(m - self.lo))
    }
}
