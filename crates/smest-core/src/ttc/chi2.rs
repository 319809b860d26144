//! Chi-square quantiles and unit-ball volumes for the Kalman baseline (SPEC 7.4): the
//! regularized incomplete gamma function (series / continued fraction) inverted by bisection.
//! Integer degrees of freedom d >= 1 only (ln Gamma(d/2) is then exact by recurrence).

use crate::{Error, Result};

/// ln Gamma(d / 2) for an integer d >= 1.
pub fn ln_gamma_half(d: usize) -> f64 {
    let mut s = 0.0;
    if d % 2 == 0 {
        for k in 1..d / 2 {
            s += (k as f64).ln();
        }
    } else {
        s = 0.5 * std::f64::consts::PI.ln();
        for k in 1..=d / 2 {
            s += (k as f64 - 0.5).ln();
        }
    }
    s
}

/// The regularized lower incomplete gamma P(d/2, x), i.e. the chi-square CDF at 2x.
fn lower_gamma_p(d: usize, x: f64) -> f64 {
    let a = d as f64 / 2.0;
    if x <= 0.0 {
        return 0.0;
    }
    let front = (-x + a * x.ln() - ln_gamma_half(d)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum) = (1.0 / a, 1.0 / a);
        for n in 1..10_000 {
            term *= x / (a + n as f64);
            sum += term;
            if term.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        (front * sum).min(1.0)
    } else {
        // Lentz's continued fraction for Q(a, x).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut dd = 1.0 / b;
        let mut h = dd;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            dd = an * dd + b;
            if dd.abs() < tiny {
                dd = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            dd = 1.0 / dd;
            let del = dd * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - front * h).max(0.0)
    }
}

/// The chi-square CDF with d degrees of freedom at x.
pub fn chi2_cdf(d: usize, x: f64) -> f64 {
    lower_gamma_p(d, 0.5 * x)
}

/// The quantile x with chi2_cdf(d, x) = prob, for d >= 1 and 0 < prob < 1.
pub fn chi2_quantile(d: usize, prob: f64) -> Result<f64> {
    if d == 0 {
        return Err(Error::Invalid(
            "chi-square degrees of freedom must be >= 1".into(),
        ));
    }
    if !(prob > 0.0 && prob < 1.0) {
        return Err(Error::Invalid(format!(
            "confidence level must be in (0, 1), got {prob}"
        )));
    }
    let (mut lo, mut hi) = (0.0, (d as f64).max(1.0));
    while chi2_cdf(d, hi) < prob {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(d, mid) < prob {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Volume of the unit ball in R^d: pi^(d/2) / Gamma(d/2 + 1).
pub fn unit_ball_volume(d: usize) -> f64 {
    let ln = 0.5 * d as f64 * std::f64::consts::PI.ln() - ln_gamma_half(d + 2);
    ln.exp()
}
