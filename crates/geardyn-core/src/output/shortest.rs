//! The shortest round-trip decimal digits of a normal `f64`, as an integer and an exponent.
//!
//! [`super::float`] needs the digits and the decimal exponent, not a laid-out string; the
//! `zmij` crate computes them (Schubfach with Xiang JunBo's single-candidate scaling, and
//! Dougall Johnson's compact table of powers of ten) but only returns text, in one of several
//! layouts that [`super::float`] would have to take apart again — more work than finding the
//! digits. This module is zmij 1.0.23's `to_decimal` for a regular normal double (one whose
//! significand bits are not all zero; powers of two and subnormals, rare in geardyn's output,
//! go through zmij's text), ported to plain safe Rust without its lookup-table and assembly
//! tweaks. [`super::float`]'s tests compare the result with `format!("{:e}")` on millions of
//! numbers.
//!
//! zmij is a Rust port by David Tolnay of Victor Zverovich's C++ zmij, under the MIT license:
//!
//! > Permission is hereby granted, free of charge, to any person obtaining a copy of this
//! > software and associated documentation files (the "Software"), to deal in the Software
//! > without restriction, including without limitation the rights to use, copy, modify, merge,
//! > publish, distribute, sublicense, and/or sell copies of the Software, and to permit persons
//! > to whom the Software is furnished to do so, subject to the following conditions:
//! >
//! > The above copyright notice and this permission notice shall be included in all copies or
//! > substantial portions of the Software.
//! >
//! > THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED,
//! > INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A PARTICULAR
//! > PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT HOLDERS BE LIABLE
//! > FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR
//! > OTHERWISE, ARISING FROM, OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER
//! > DEALINGS IN THE SOFTWARE.

/// `x` = `digits` · 10^`exp` with the fewest digits that read back as `x` (the closest such
/// number; `digits` may end in zeros), for a finite normal `x` whose significand bits are not
/// all zero; `None` for any other `x`.
#[inline]
pub fn shortest(x: f64) -> Option<(u64, i32)> {
    let bits = x.to_bits();
    let raw_exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1 << 52) - 1);
    if raw_exp == 0 || raw_exp == 0x7ff || frac == 0 {
        return None;
    }
    let bin_sig = frac | 1 << 52;
    let bin_exp = raw_exp - 1075;
    let dec_exp = compute_dec_exp(bin_exp);
    // zmij's shift is in −1 … 1 before EXTRA_SHIFT (u8 wrapping there).
    let shift = (compute_exp_shift(bin_exp, dec_exp + 1) + EXTRA_SHIFT as i32) as u32;
    let even = 1 - (bin_sig & 1);
    let (hi, lo) = POW10[(-dec_exp - 1 + 293) as usize];
    let (p_hi, p_lo) = umul192_hi128(hi, lo, bin_sig << shift);
    let mut integral = p_hi >> EXTRA_SHIFT;
    let fractional = (p_hi << (64 - EXTRA_SHIFT)) | (p_lo >> EXTRA_SHIFT);
    let half_ulp = (hi >> (EXTRA_SHIFT + 1 - shift)) + even;
    let round_up = fractional.wrapping_add(half_ulp) < fractional;
    let round_down = half_ulp > fractional;
    integral += u64::from(round_up);
    if !(round_up || round_down) {
        // The shorter candidate is out of the rounding interval: one more digit.
        let mut digit = umul128_add_hi64(fractional, 10, (1 << 63) + 6);
        if fractional == 1 << 62 {
            digit = 2; // round 2.5 to 2
        }
        return Some((integral * 10 + digit, dec_exp));
    }
    Some((integral, dec_exp + 1))
}

/// Bits below the integral part of the scaled significand.
const EXTRA_SHIFT: u32 = 6;

/// floor(log10(2^bin_exp)).
#[inline]
const fn compute_dec_exp(bin_exp: i32) -> i32 {
    (bin_exp * 315_653) >> 20
}

/// The shift that puts the scaled significand's point at a fixed bit (zmij's
/// `compute_exp_shift`).
#[inline]
const fn compute_exp_shift(bin_exp: i32, dec_exp: i32) -> i32 {
    let pow10_bin_exp = (-dec_exp * 217_707) >> 16;
    bin_exp + pow10_bin_exp + 1
}

#[inline]
const fn umul128_hi64(x: u64, y: u64) -> u64 {
    ((x as u128 * y as u128) >> 64) as u64
}

/// (x·y + c) >> 64.
#[inline]
fn umul128_add_hi64(x: u64, y: u64, c: u64) -> u64 {
    ((u128::from(x) * u128::from(y) + u128::from(c)) >> 64) as u64
}

/// The high 128 bits of the 192-bit product (x_hi·2^64 + x_lo)·y.
#[inline]
fn umul192_hi128(x_hi: u64, x_lo: u64, y: u64) -> (u64, u64) {
    let p = x_hi as u128 * y as u128;
    let lo = (p as u64).wrapping_add(umul128_hi64(x_lo, y));
    ((p >> 64) as u64 + u64::from(lo < p as u64), lo)
}

/// 128-bit significands of 10^k rounded down, k = −293 … 324 (hi, lo).
static POW10: [(u64, u64); 618] = pow10_table();

/// The table, computed at compile time from 10^(28i − 303) and 10^j (j < 28) with a fixup
/// bit per entry (Dougall Johnson's method, as in zmij).
const fn pow10_table() -> [(u64, u64); 618] {
    let mut data = [(0, 0); 618];
    let mut i = 0;
    while i < 618 {
        data[i] = pow10_entry(i as u32);
        i += 1;
    }
    data
}

const fn pow10_entry(i: u32) -> (u64, u64) {
    let m = POW10_MINOR[((i + 10) % 28) as usize];
    let (h_hi, h_lo) = POW10_MAJOR[((i + 10) / 28) as usize];
    let h1 = umul128_hi64(h_lo, m);
    let c0 = h_lo.wrapping_mul(m);
    let c1 = h1.wrapping_add(h_hi.wrapping_mul(m));
    let c2 = (c1 < h1) as u64 + umul128_hi64(h_hi, m);
    let (hi, lo) = if (c2 >> 63) != 0 {
        (c2, c1)
    } else {
        ((c2 << 1) | (c1 >> 63), (c1 << 1) | (c0 >> 63))
    };
    (
        hi,
        lo - ((POW10_FIXUPS[(i >> 5) as usize] >> (i & 31)) & 1) as u64,
    )
}

const POW10_MINOR: [u64; 28] = [
    0x8000000000000000,
    0xa000000000000000,
    0xc800000000000000,
    0xfa00000000000000,
    0x9c40000000000000,
    0xc350000000000000,
    0xf424000000000000,
    0x9896800000000000,
    0xbebc200000000000,
    0xee6b280000000000,
    0x9502f90000000000,
    0xba43b74000000000,
    0xe8d4a51000000000,
    0x9184e72a00000000,
    0xb5e620f480000000,
    0xe35fa931a0000000,
    0x8e1bc9bf04000000,
    0xb1a2bc2ec5000000,
    0xde0b6b3a76400000,
    0x8ac7230489e80000,
    0xad78ebc5ac620000,
    0xd8d726b7177a8000,
    0x878678326eac9000,
    0xa968163f0a57b400,
    0xd3c21bcecceda100,
    0x84595161401484a0,
    0xa56fa5b99019a5c8,
    0xcecb8f27f4200f3a,
];

const POW10_MAJOR: [(u64, u64); 23] = [
    (0xaf8e5410288e1b6f, 0x07ecf0ae5ee44dda), // -303
    (0xb1442798f49ffb4a, 0x99cd11cfdf41779d), // -275
    (0xb2fe3f0b8599ef07, 0x861fa7e6dcb4aa15), // -247
    (0xb4bca50b065abe63, 0x0fed077a756b53aa), // -219
    (0xb67f6455292cbf08, 0x1a3bc84c17b1d543), // -191
    (0xb84687c269ef3bfb, 0x3d5d514f40eea742), // -163
    (0xba121a4650e4ddeb, 0x92f34d62616ce413), // -135
    (0xbbe226efb628afea, 0x890489f70a55368c), // -107
    (0xbdb6b8e905cb600f, 0x5400e987bbc1c921), //  -79
    (0xbf8fdb78849a5f96, 0xde98520472bdd034), //  -51
    (0xc16d9a0095928a27, 0x75b7053c0f178294), //  -23
    (0xc350000000000000, 0x0000000000000000), //    5
    (0xc5371912364ce305, 0x6c28000000000000), //   33
    (0xc722f0ef9d80aad6, 0x424d3ad2b7b97ef6), //   61
    (0xc913936dd571c84c, 0x03bc3a19cd1e38ea), //   89
    (0xcb090c8001ab551c, 0x5cadf5bfd3072cc6), //  117
    (0xcd036837130890a1, 0x36dba887c37a8c10), //  145
    (0xcf02b2c21207ef2e, 0x94f967e45e03f4bc), //  173
    (0xd106f86e69d785c7, 0xe13336d701beba52), //  201
    (0xd31045a8341ca07c, 0x1ede48111209a051), //  229
    (0xd51ea6fa85785631, 0x552a74227f3ea566), //  257
    (0xd732290fbacaf133, 0xa97c177947ad4096), //  285
    (0xd94ad8b1c7380874, 0x18375281ae7822bc), //  313
];

const POW10_FIXUPS: [u32; 20] = [
    0x0a4e363f, 0x00001840, 0x00006400, 0x24200040, 0x00000000, 0x0c000000, 0x82c81380, 0x5e4ce01f,
    0xd730f60f, 0x0000001b, 0x00000000, 0xcdf7fffc, 0x6e8201d8, 0x40cd3fd1, 0xdb642501, 0x00000d0d,
    0x14042400, 0x53713840, 0x11781db4, 0x00000000,
];
