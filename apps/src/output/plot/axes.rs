//! Data ranges and tick labels: [`range`] and [`log_range`] (the axis box, padded),
//! [`tick`] and [`tick_pow10`] (labels without float noise or "-0"), and how one axis
//! is labelled (integer axes only at integers, a log axis at powers of ten).

/// `[lo, hi]` of the finite values, padded by 5 % (a degenerate range is widened).
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// `[lo, hi]` of the positive finite values for a log axis, padded by 5 % of the decades
/// (at least 0.1 decade): the axis ends at the data, not at a fixed floor.
pub fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    let (a, b) = (lo.log10(), hi.log10());
    let pad = (0.05 * (b - a)).max(0.1);
    (10f64.powf(a - pad), 10f64.powf(b + pad))
}

/// A tick label: at most 4 significant digits, no float noise, "0" for values within
/// 10⁻⁹ of the axis `span` of zero (never "-0"), an exponent only below 10⁻³ or from 10⁵.
pub fn tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let r: f64 = format!("{v:.3e}").parse().unwrap_or(v);
    if r.abs() >= 1e5 || r.abs() < 1e-3 {
        format!("{r:e}")
    } else {
        format!("{r}")
    }
}

/// A log-axis tick label: `10ᵏ` at a power of ten; other ticks are labelled (by
/// [`tick`]) only when the axis spans under two decades.
pub fn tick_pow10(v: f64, decades: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let l = v.log10();
    if (l - l.round()).abs() < 1e-6 {
        return format!("10{}", superscript(l.round() as i64));
    }
    if decades < 2.0 {
        tick(v, v)
    } else {
        String::new()
    }
}

fn superscript(k: i64) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits = k.unsigned_abs().to_string();
    let sign = if k < 0 { "⁻" } else { "" };
    sign.chars()
        .chain(digits.bytes().map(|b| D[usize::from(b - b'0')]))
        .collect()
}

/// An integer axis: every value an integer. Its ticks are labelled only at integers.
pub(super) fn integral(values: impl Iterator<Item = f64>) -> bool {
    let mut any = false;
    for v in values.filter(|v| v.is_finite()) {
        if (v - v.round()).abs() > 1e-9 {
            return false;
        }
        any = true;
    }
    any
}

/// How one axis's ticks are labelled.
#[derive(Clone, Copy)]
pub(super) struct Axis {
    /// `hi − lo`.
    pub(super) span: f64,
    /// Labelled only at integers.
    pub(super) integer: bool,
    /// Decades of a log axis.
    pub(super) log: Option<f64>,
}

impl Axis {
    pub(super) fn linear(lo: f64, hi: f64, integer: bool) -> Self {
        Axis {
            span: hi - lo,
            integer,
            log: None,
        }
    }

    pub(super) fn label(self, v: f64) -> String {
        match self.log {
            Some(d) => tick_pow10(v, d),
            None if self.integer && (v - v.round()).abs() > 1e-6 * self.span.max(1.0) => {
                String::new()
            }
            None => tick(v, self.span),
        }
    }

    /// Light (minor) grid lines per labelled interval: plotters' 10, and on an integer
    /// axis only as many as keep them at integers (at most one per unit: none on a
    /// short axis).
    pub(super) fn light_lines(self) -> usize {
        if self.integer {
            ((self.span / self.count() as f64).floor() as usize).min(10)
        } else {
            10
        }
    }

    /// Number of labels: one per integer on a short integer axis, else 10.
    pub(super) fn count(self) -> usize {
        if self.integer && self.span < 10.0 {
            (self.span.floor() as usize + 1).max(2)
        } else {
            10
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_no_noise_and_no_negative_zero() {
        assert_eq!(tick(-0.0, 1.0), "0");
        assert_eq!(tick(-1.3e-17, 400.0), "0");
        assert_eq!(tick(0.30000000000000004, 1.0), "0.3");
        assert_eq!(tick(9.999999999999998e-8, 1e-6), "1e-7");
        assert_eq!(tick(-150.0, 400.0), "-150");
        assert_eq!(tick(123456.0, 1e6), "1.235e5");
        let mut x = 0.1234567f64;
        for _ in 0..200 {
            x = (x * 7.77 + 0.31) % 1000.0 - 500.0;
            let s = tick(x, 1000.0);
            assert_ne!(s, "-0");
            let digits = s
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(|c| c.is_ascii_digit())
                .collect::<String>();
            let significant = digits.trim_start_matches('0').len();
            assert!(significant <= 4, "{x} printed as {s}");
        }
    }

    #[test]
    fn log_ticks_are_powers_of_ten() {
        assert_eq!(tick_pow10(9.999999999999998e-8, 4.0), "10⁻⁷");
        assert_eq!(tick_pow10(1000.0, 4.0), "10³");
        assert_eq!(tick_pow10(1.0, 4.0), "10⁰");
        assert_eq!(tick_pow10(3.0, 4.0), "");
        assert_eq!(tick_pow10(3.0, 1.0), "3");
        let (lo, hi) = log_range([1.0, 5000.0].into_iter());
        assert!(lo > 0.5 && hi < 1e4, "{lo} {hi}");
    }

    #[test]
    fn index_axes_label_integers_only() {
        let a = Axis::linear(0.95, 2.05, true);
        assert_eq!(a.label(1.0), "1");
        assert_eq!(a.label(1.5), "");
        assert!(integral([1.0, 2.0, 7.0].into_iter()));
        assert!(!integral([1.0, 2.5].into_iter()));
        // no minor grid line between integers: none on a short axis, at most one per
        // unit on a long one
        assert_eq!(Axis::linear(-0.5, 6.5, true).light_lines(), 0);
        assert_eq!(Axis::linear(-0.5, 15.5, true).light_lines(), 1);
        assert_eq!(Axis::linear(0.0, 1000.0, true).light_lines(), 10);
        assert_eq!(Axis::linear(0.0, 1.0, false).light_lines(), 10);
    }
}
