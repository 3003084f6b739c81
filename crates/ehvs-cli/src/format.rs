//! How numbers, polynomials and transfer functions look in the text and
//! JSON output of every subcommand.

use ehvs::lti::{Complex64, Poly, Tf};
use serde::Serialize;

/// `x` to `n` significant digits: fixed notation for 1e-4 <= |x| < 1e6,
/// exponent notation otherwise; `inf`, `-inf`, `-` (NaN).
pub fn sig(x: f64, n: usize) -> String {
    if x.is_nan() {
        return "-".to_owned();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let n = n.max(1);
    let e = x.abs().log10().floor() as i32;
    if (-4..6).contains(&e) {
        let dec = (n as i32 - 1 - e).max(0) as usize;
        format!("{x:.dec$}")
    } else {
        format!("{x:.*e}", n - 1)
    }
}

/// `x` to 10 significant digits without trailing zeros.
pub fn short(x: f64) -> String {
    let s = sig(x, 10);
    let (mantissa, exp) = match s.split_once('e') {
        Some((m, e)) => (m.to_owned(), format!("e{e}")),
        None => (s.clone(), String::new()),
    };
    let m = if mantissa.contains('.') {
        mantissa
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_owned()
    } else {
        mantissa
    };
    format!("{m}{exp}")
}

/// `x` in its shortest round-trip form, in exponent notation outside
/// 1e-4 <= |x| < 1e16 (`0.1`, `3`, `1e300`, `-2.5e-7`), never hundreds of
/// digits as `{}` prints a huge or tiny f64; `inf`, `-inf`, `NaN`.
pub fn num(x: f64) -> String {
    let s = format!("{x:?}");
    match s.strip_suffix(".0") {
        Some(whole) => whole.to_owned(),
        None => s,
    }
}

/// A finite number or `-` / `inf`.
pub fn opt_num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => num(x),
        Some(x) if x.is_infinite() => "inf".to_owned(),
        _ => "-".to_owned(),
    }
}

/// `c0 s^n + … + cn` with the given coefficients.
pub fn poly_string(c: &[f64]) -> String {
    let n = c.len().saturating_sub(1);
    let mut out = String::new();
    for (i, &v) in c.iter().enumerate() {
        if v == 0.0 && c.len() > 1 {
            continue;
        }
        let p = n - i;
        let mag = v.abs();
        let sign = if v < 0.0 { "-" } else { "+" };
        if out.is_empty() {
            if v < 0.0 {
                out.push('-');
            }
        } else {
            out.push_str(&format!(" {sign} "));
        }
        let coef = if (mag - 1.0).abs() < f64::EPSILON && p > 0 {
            String::new()
        } else {
            short(mag)
        };
        let var = match p {
            0 => String::new(),
            1 => "s".to_owned(),
            _ => format!("s^{p}"),
        };
        let sep = if coef.is_empty() || var.is_empty() {
            ""
        } else {
            " "
        };
        out.push_str(&format!("{coef}{sep}{var}"));
    }
    if out.is_empty() { "0".to_owned() } else { out }
}

/// `(num)/(den)`.
pub fn tf_string(t: &Tf) -> String {
    format!(
        "({})/({})",
        poly_string(t.num().coeffs()),
        poly_string(t.den().coeffs())
    )
}

/// `±` and the magnitude of an imaginary part, as a pole is written
/// (`-0.5 + 2j`).
pub fn im_sign(im: f64) -> char {
    if im < 0.0 { '-' } else { '+' }
}

/// A transfer function in JSON: `{"num": [..], "den": [..]}`, highest
/// power first.
#[derive(Debug, Serialize)]
pub struct TfJson<'a> {
    /// Numerator coefficients.
    pub num: &'a Poly,
    /// Denominator coefficients.
    pub den: &'a Poly,
}

impl<'a> From<&'a Tf> for TfJson<'a> {
    fn from(t: &'a Tf) -> Self {
        Self {
            num: t.num(),
            den: t.den(),
        }
    }
}

/// A pole in JSON: `{"re": .., "im": ..}`.
#[derive(Debug, Serialize)]
pub struct PoleJson {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl From<&Complex64> for PoleJson {
    fn from(p: &Complex64) -> Self {
        Self { re: p.re, im: p.im }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Expected texts written by hand from the rule (shortest round trip,
    /// exponent outside [1e-4, 1e16)).
    #[test]
    fn num_is_short_and_round_trips() {
        for (x, want) in [
            (0.1, "0.1"),
            (3.0, "3"),
            (-0.0, "-0"),
            (1e300, "1e300"),
            (-2.5e-7, "-2.5e-7"),
            (30.000000000000004, "30.000000000000004"),
            (1e16, "1e16"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(num(x), want);
            if x.is_finite() {
                assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
            }
        }
        assert!(num(5e-324).len() < 10 && num(f64::MAX).len() < 25);
    }

    #[test]
    fn numbers_and_polynomials_read_as_written() {
        assert_eq!(sig(0.011537, 6), "0.0115370");
        assert_eq!(sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(sig(f64::NAN, 3), "-");
        assert_eq!(short(2.5), "2.5");
        assert_eq!(short(1e7), "1e7");
        assert_eq!(opt_num(Some(f64::INFINITY)), "inf");
        assert_eq!(opt_num(None), "-");
        assert_eq!(poly_string(&[1.0, -3.0, 0.0, 2.5]), "s^3 - 3 s^2 + 2.5");
        assert_eq!(poly_string(&[0.0]), "0");
        let t = Tf::new([21.62076, 14.488049], [1.0, 22.163734, 13.738445]).unwrap();
        assert_eq!(
            tf_string(&t),
            "(21.62076 s + 14.488049)/(s^2 + 22.163734 s + 13.738445)"
        );
    }
}
