//! Fast shortest round-trip formatting of `f64` in exactly Rust's `{:e}` form.
//!
//! geardyn's CSV files hold numbers as `format!("{:e}", x)` writes them: the shortest digit
//! string that parses back to the same `f64`, in scientific notation without a `+` and without
//! trailing zeros (`5.271504518063e-5`, `0e0`, `-0e0`, `1e8`, `-3.5e-7`, `NaN`, `inf`, `-inf`).
//! `core::fmt` finds those digits with Grisu and a Dragon fallback and then assembles them
//! through the formatting machinery — most of the time of writing a large `timeseries.csv`.
//!
//! [`push_exp`] gets the same shortest digits as an integer and an exponent from
//! [`shortest`](super::shortest) (the Schubfach of the `zmij` crate, serde_json's formatter)
//! and writes them in the `{:e}` layout directly: about 110 instructions a number against 560
//! for taking zmij's text apart and 1000+ for `core::fmt`. The rare numbers it does not cover
//! (zero, subnormals, powers of two, non-finite, possible exact ties) take zmij's text. Both
//! produce the shortest digit string that round-trips and, among those, the one closest to the
//! exact value, so the digits agree; the tests compare the two on millions of random bit
//! patterns and on the edge cases (zeros, subnormals, powers of ten, integers, extremes).

use super::shortest::shortest;

/// Appends `x` to `out` exactly as `format!("{x:e}")` would.
#[inline]
pub fn push_exp(out: &mut Vec<u8>, x: f64) {
    let mut buf = [0u8; 32];
    let n = write_exp(&mut buf, x);
    // A fixed-size copy and a truncation: cheaper than a variable-length memmove call.
    let old = out.len();
    out.extend_from_slice(&buf);
    out.truncate(old + n);
}

/// Writes `x` in the `{:e}` form into `buf`; returns the length (at most 24).
///
/// The digits and exponent come from [`shortest`] as an integer of 15–17 digits, laid out as
/// 17 digit bytes (one, then two groups of eight made at once by [`eight_digits`]); the
/// trailing zeros are counted on those bytes. Zero, subnormals, powers of two, non-finite
/// numbers and possible exact ties go to [`write_exp_exact`].
#[inline]
fn write_exp(buf: &mut [u8; 32], x: f64) -> usize {
    let Some((d, q)) = shortest(x) else {
        return write_exp_exact(buf, x);
    };
    const E8: u64 = 100_000_000;
    let total = 15 + usize::from(d >= E8 * E8 / 10) + usize::from(d >= E8 * E8);
    let (top, mid, low) = (d / (E8 * E8), (d / E8 % E8) as u32, (d % E8) as u32);
    let (mid_b, low_b) = (eight_digits(mid), eight_digits(low));
    // Trailing `0` bytes of a group: the last digit is its most significant byte.
    let zeros = |w: u64| ((w ^ 0x3030_3030_3030_3030).leading_zeros() / 8) as usize;
    let trailing = match (low, mid) {
        (1.., _) => zeros(low_b),
        (0, 1..) => 8 + zeros(mid_b),
        (0, 0) => 16,
    };
    let (n, q) = (total - trailing, q + trailing as i32);
    if could_be_midpoint(x.abs(), q) {
        return write_exp_exact(buf, x);
    }
    let mut field = [0u8; 36];
    field[0] = b'0' + top as u8;
    field[1..9].copy_from_slice(&mid_b.to_le_bytes());
    field[9..17].copy_from_slice(&low_b.to_le_bytes());
    let first = 17 - total;
    let neg = usize::from(x.is_sign_negative());
    buf[0] = b'-';
    buf[neg] = field[first];
    buf[neg + 1] = b'.';
    buf[neg + 2..neg + 18].copy_from_slice(&field[first + 1..first + 17]);
    let mut len = neg + n + usize::from(n > 1);
    buf[len] = b'e';
    len += 1;
    len + write_small_exp(&mut buf[len..len + 4], q + n as i32 - 1)
}

/// The eight decimal digits of `v` < 10^8 as ASCII bytes, the first in the lowest byte: split
/// into halves, quarters and digits in the lanes of one u64 (divisions by multiplication).
#[inline]
fn eight_digits(v: u32) -> u64 {
    let z = u64::from(v / 10_000) | (u64::from(v % 10_000) << 32);
    let hundreds = ((z * 10_486) >> 20) & 0x0000_007f_0000_007f;
    let z = hundreds | ((z - hundreds * 100) << 16);
    let tens = ((z * 103) >> 10) & 0x000f_000f_000f_000f;
    let z = tens | ((z - tens * 10) << 8);
    z | 0x3030_3030_3030_3030
}

/// Writes a decimal exponent (|e| < 1000) into `out`; returns the length.
#[inline]
fn write_small_exp(out: &mut [u8], e: i32) -> usize {
    out[0] = b'-';
    let sign = usize::from(e < 0);
    let a = e.unsigned_abs();
    if a < 10 {
        out[sign] = b'0' + a as u8;
        sign + 1
    } else if a < 100 {
        out[sign] = b'0' + (a / 10) as u8;
        out[sign + 1] = b'0' + (a % 10) as u8;
        sign + 2
    } else {
        out[sign] = b'0' + (a / 100) as u8;
        out[sign + 1] = b'0' + (a / 10 % 10) as u8;
        out[sign + 2] = b'0' + (a % 10) as u8;
        sign + 3
    }
}

/// Writes `x` in the `{:e}` form into `buf`; returns the length (at most 24). Handles every
/// case, the rare exact ties included; [`write_exp`] is the fast path for the common layouts.
fn write_exp_exact(buf: &mut [u8; 32], x: f64) -> usize {
    if !x.is_finite() {
        let s: &[u8] = match x {
            f64::INFINITY => b"inf",
            f64::NEG_INFINITY => b"-inf",
            _ => b"NaN",
        };
        buf[..s.len()].copy_from_slice(s);
        return s.len();
    }
    let mut z = zmij::Buffer::new();
    let s = z.format_finite(x).as_bytes();
    let neg = s[0] == b'-';
    let s = &s[usize::from(neg)..];
    let (mantissa, exp) = split_exponent(s);
    // Significant digits (no point, no leading or trailing zeros) and where the point was.
    let mut digits = [b'0'; 24];
    let (mut n, mut point, mut lead) = (0usize, mantissa.len(), 0usize);
    for (i, &c) in mantissa.iter().enumerate() {
        if c == b'.' {
            point = i;
        } else if n == 0 && c == b'0' {
            lead += 1;
        } else {
            digits[n & 15 | n & 16] = c;
            n += 1;
        }
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    buf[0] = b'-';
    let mut len = usize::from(neg);
    if n == 0 {
        buf[len..len + 3].copy_from_slice(b"0e0");
        return len + 3;
    }
    let mut e10 = exp + point as i32 - 1 - lead as i32;
    let q = e10 + 1 - n as i32;
    if could_be_midpoint(x.abs(), q) && is_midpoint(x.abs(), &digits[..n], q) {
        // An exact tie between the last digit and the next one up: zmij rounds to even,
        // core::fmt rounds up.
        (n, e10) = round_up(&mut digits, n, e10);
    }
    buf[len] = digits[0];
    buf[len + 1] = b'.';
    // Fixed-size copy of all digit slots; only the first n − 1 count.
    buf[len + 2..len + 2 + 19].copy_from_slice(&digits[1..20]);
    len += if n > 1 { n + 1 } else { 1 };
    buf[len] = b'e';
    len + 1 + write_int(&mut buf[len + 1..], e10 as i64)
}

/// Adds one unit in the last of the `n` digits, dropping the trailing zeros it makes; returns
/// the new digit count and first-digit exponent.
fn round_up(digits: &mut [u8; 24], mut n: usize, e10: i32) -> (usize, i32) {
    let mut i = n;
    loop {
        if i == 0 {
            // 9…9 + 1 = 10…0: one digit, one decade up.
            digits[0] = b'1';
            return (1, e10 + 1);
        }
        i -= 1;
        if digits[i] == b'9' {
            digits[i] = b'0';
        } else {
            digits[i] += 1;
            break;
        }
    }
    while n > 1 && digits[n - 1] == b'0' {
        n -= 1;
    }
    (n, e10)
}

/// `x = m·2^e`; a tie (d + ½)·10^q needs t + e + 1 = q, t the trailing zeros of m (see
/// [`is_midpoint`]): a cheap test that rules out almost every number.
#[inline]
fn could_be_midpoint(x: f64, q: i32) -> bool {
    let (m, e) = mantissa_exponent(x);
    m.trailing_zeros() as i32 + e + 1 == q
}

#[inline]
fn mantissa_exponent(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let (frac, biased) = (bits & ((1 << 52) - 1), (bits >> 52) as i32);
    if biased == 0 {
        (frac, -1074)
    } else {
        (frac | 1 << 52, biased - 1075)
    }
}

/// Whether `x` (finite, > 0) is exactly (d + ½)·10^q, d the integer of `digits`.
fn is_midpoint(x: f64, digits: &[u8], q: i32) -> bool {
    // x = m·2^e; 2x = (2d + 1)·10^q needs the odd part of m times 2^(t + e + 1) to equal the
    // odd number (2d + 1)·5^q·2^q, so t + e + 1 = q and m_odd·5^(−q) = 2d + 1 (q < 0) or
    // m_odd = (2d + 1)·5^q (q ≥ 0).
    let (m, _) = mantissa_exponent(x);
    let d = digits
        .iter()
        .fold(0u128, |v, &c| v * 10 + (c - b'0') as u128);
    let (odd, rhs) = ((m >> m.trailing_zeros()) as u128, 2 * d + 1);
    let pow5 = |k: i32| (k <= 27).then(|| 5u128.pow(k as u32));
    match q {
        q if q < 0 => pow5(-q).is_some_and(|p| odd * p == rhs),
        q => pow5(q).is_some_and(|p| odd == rhs * p),
    }
}

/// The mantissa and the value of the exponent of zmij's output (`1.5e-7`, `1e+20`, `0.001`).
#[inline]
fn split_exponent(s: &[u8]) -> (&[u8], i32) {
    match s.iter().position(|&c| c == b'e') {
        None => (s, 0),
        Some(i) => {
            let (neg, digits) = match &s[i + 1..] {
                [b'-', rest @ ..] => (true, rest),
                [b'+', rest @ ..] => (false, rest),
                rest => (false, rest),
            };
            let v = digits.iter().fold(0i32, |v, &c| v * 10 + (c - b'0') as i32);
            (&s[..i], if neg { -v } else { v })
        }
    }
}

/// Appends an integer in decimal.
#[inline]
pub fn push_int(out: &mut Vec<u8>, v: i64) {
    let mut buf = [0u8; 20];
    let n = write_int(&mut buf, v);
    out.extend_from_slice(&buf[..n]);
}

/// Writes an integer in decimal into `buf` (room for 20 bytes); returns the length.
#[inline]
fn write_int(buf: &mut [u8], v: i64) -> usize {
    let sign = usize::from(v < 0);
    buf[0] = b'-';
    let mut m = v.unsigned_abs();
    let n = m.checked_ilog10().map_or(1, |l| l as usize + 1);
    for k in (0..n).rev() {
        buf[sign + k] = b'0' + (m % 10) as u8;
        m /= 10;
    }
    sign + n
}

/// `x` as `format!("{x:e}")` would write it.
pub fn exp_string(x: f64) -> String {
    let mut v = Vec::with_capacity(24);
    push_exp(&mut v, x);
    String::from_utf8(v).expect("ASCII")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: f64) {
        assert_eq!(
            exp_string(x),
            format!("{x:e}"),
            "bits {:#018x}",
            x.to_bits()
        );
    }

    #[test]
    fn edge_cases_match_core_fmt() {
        let mut cases = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e8,
            -3.5e-7,
            5.271504518063e-5,
            0.1,
            0.3,
            1.0 / 3.0,
            123456789.0,
            9007199254740993.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            2.2250738585072004e-308,
            5e-324,
            1.3e8,
            2.5e8,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for e in -325..=308 {
            cases.push(format!("1e{e}").parse().unwrap());
            cases.push(format!("9.999999999999999e{e}").parse().unwrap());
        }
        for i in 0..=2000 {
            cases.push(i as f64);
            cases.push(-(i as f64) * 1000.0);
            cases.push(i as f64 / 1000.0);
        }
        for b in 0..2048u64 {
            // Every exponent with the smallest, largest and a middle mantissa.
            for m in [0, 1, 0x8_0000_0000_0000, 0xf_ffff_ffff_ffff] {
                cases.push(f64::from_bits(b << 52 | m));
            }
        }
        for x in cases {
            check(x);
        }
    }

    #[test]
    fn random_bit_patterns_match_core_fmt() {
        // xorshift64*: 2 million patterns over the whole f64 range, then 1 million in the range
        // of the timeseries values (1e-13 … 1e9).
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            s.wrapping_mul(0x2545_F491_4F6C_DD1D)
        };
        for _ in 0..2_000_000 {
            check(f64::from_bits(next()));
        }
        for _ in 0..1_000_000 {
            let r = next();
            let mag = 10f64.powf(-13.0 + 22.0 * (r >> 11) as f64 / (1u64 << 53) as f64);
            check(if r & 1 == 0 { mag } else { -mag });
        }
    }

    /// `cargo test --release --lib float -- --ignored --nocapture`: time per number.
    #[test]
    #[ignore]
    fn speed() {
        let xs: Vec<f64> = (0..1_000_000)
            .map(|i| (i as f64 * 0.618).sin() * 10f64.powi(i % 13 - 8))
            .collect();
        let mut out = Vec::with_capacity(30_000_000);
        let t = std::time::Instant::now();
        for &x in &xs {
            push_exp(&mut out, x);
        }
        let fast = t.elapsed().as_secs_f64();
        let mut s = String::with_capacity(30_000_000);
        let t = std::time::Instant::now();
        for &x in &xs {
            use std::fmt::Write as _;
            let _ = write!(s, "{x:e}");
        }
        let slow = t.elapsed().as_secs_f64();
        assert_eq!(out, s.as_bytes());
        let t = std::time::Instant::now();
        let mut total = 0;
        for &x in &xs {
            total += zmij::Buffer::new().format_finite(x).len();
        }
        let bare = t.elapsed().as_secs_f64();
        println!(
            "push_exp {:.1} ns, core::fmt {:.1} ns, zmij alone {:.1} ns per number ({total})",
            fast * 1e3,
            slow * 1e3,
            bare * 1e3
        );
    }

    #[test]
    fn integers_match_display() {
        for v in [0i64, 1, -1, 9, 10, -1234567, i64::MAX, i64::MIN] {
            let mut out = Vec::new();
            push_int(&mut out, v);
            assert_eq!(String::from_utf8(out).unwrap(), v.to_string());
        }
    }
}
