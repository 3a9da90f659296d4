//! Numbers the contact law is written over once: `f64` for one contact, and
//! [`Lanes`] for [`LANES`] contacts side by side, lane by lane, in loops the
//! compiler turns into vector instructions. Only IEEE-754's correctly rounded
//! operations are used (add, subtract, multiply, divide, square root, compare;
//! no fused multiply–add), so every lane gives bitwise what the `f64` code
//! gives, on any vector width or none.

use std::ops::{Add, Mul, Neg, Sub};

/// Contacts computed together by the pair pass: a 256-bit register of `f64`
/// (eight lanes, a 512-bit register, spilled more and ran no faster on the
/// bench kit's bed: docs/PERFORMANCE.md).
pub(crate) const LANES: usize = 4;

/// A number, or a bundle of them computed alike, as the contact law needs it.
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// A truth value per number.
    type Mask: Copy;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// `self / other`.
    fn div(self, other: Self) -> Self;
    /// The square root.
    fn sqrt(self) -> Self;
    /// The larger, as `f64::max`.
    fn max(self, other: Self) -> Self;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// Both.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Either.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `if mask { yes } else { no }`, lane by lane.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn div(self, other: Self) -> Self {
        self / other
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        if mask {
            yes
        } else {
            no
        }
    }
}

/// [`LANES`] numbers computed alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lanes(pub [f64; LANES]);

impl Lanes {
    /// Lane by lane `f(self, other)`.
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }

    /// Lane by lane `f(self)`.
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }

    /// Lane by lane `f(self, other)` as a mask.
    #[inline(always)]
    fn test(self, other: Self, f: impl Fn(f64, f64) -> bool) -> [bool; LANES] {
        std::array::from_fn(|l| f(self.0[l], other.0[l]))
    }
}

impl Add for Lanes {
    type Output = Self;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self.zip(other, |a, b| a + b)
    }
}

impl Sub for Lanes {
    type Output = Self;
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        self.zip(other, |a, b| a - b)
    }
}

impl Mul for Lanes {
    type Output = Self;
    #[inline(always)]
    fn mul(self, other: Self) -> Self {
        self.zip(other, |a, b| a * b)
    }
}

impl Neg for Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl Real for Lanes {
    type Mask = [bool; LANES];
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; LANES])
    }
    #[inline(always)]
    fn div(self, other: Self) -> Self {
        self.zip(other, |a, b| a / b)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.zip(other, f64::max)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Self::Mask {
        self.test(other, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> Self::Mask {
        self.test(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Self::Mask {
        self.test(other, |a, b| a == b)
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|l| a[l] & b[l])
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|l| a[l] | b[l])
    }
    #[inline(always)]
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self {
        Self(std::array::from_fn(|l| {
            if mask[l] {
                yes.0[l]
            } else {
                no.0[l]
            }
        }))
    }
}

/// A 3-vector of [`Real`]s, its products in nalgebra's order of operations
/// (so that `V3<f64>` gives bitwise what `Vector3<f64>` gives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Real> V3<T> {
    /// `(0, 0, 0)`.
    #[inline(always)]
    pub fn zeros() -> Self {
        let zero = T::splat(0.0);
        Self {
            x: zero,
            y: zero,
            z: zero,
        }
    }

    /// Each component times `k`.
    #[inline(always)]
    pub fn scale(self, k: T) -> Self {
        Self {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
        }
    }

    /// The dot product (nalgebra's `a + b + c`).
    #[inline(always)]
    pub fn dot(self, other: Self) -> T {
        self.x * other.x + self.y * other.y + self.z * other.z
    }

    /// The squared length (nalgebra's `0 + (x² + y² + z²)`: the zero changes no bit).
    #[inline(always)]
    pub fn norm_squared(self) -> T {
        self.dot(self)
    }

    /// The cross product.
    #[inline(always)]
    pub fn cross(self, b: Self) -> Self {
        Self {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    /// `if mask { yes } else { no }`, lane by lane.
    #[inline(always)]
    pub fn select(mask: T::Mask, yes: Self, no: Self) -> Self {
        Self {
            x: T::select(mask, yes.x, no.x),
            y: T::select(mask, yes.y, no.y),
            z: T::select(mask, yes.z, no.z),
        }
    }
}

impl<T: Real> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<T: Real> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl<T: Real> Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

impl From<nalgebra::Vector3<f64>> for V3<f64> {
    #[inline(always)]
    fn from(v: nalgebra::Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<V3<f64>> for nalgebra::Vector3<f64> {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl V3<Lanes> {
    /// Lane `l`'s vector.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }

    /// The vectors `f(l)` in lanes `l`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> nalgebra::Vector3<f64>) -> Self {
        let mut v = Self::zeros();
        for l in 0..LANES {
            let u = f(l);
            (v.x.0[l], v.y.0[l], v.z.0[l]) = (u.x, u.y, u.z);
        }
        v
    }
}

impl Lanes {
    /// The numbers `f(l)` in lanes `l`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// Awkward numbers: tiny, huge, negative, zero of both signs.
    fn samples() -> Vec<Vector3<f64>> {
        let values = [
            0.0,
            -0.0,
            1e-300,
            -3.7e-9,
            2.5e-3,
            1.0 / 3.0,
            -7.25,
            4.1e7,
            9.9e250,
        ];
        let mut out = Vec::new();
        for (k, &x) in values.iter().enumerate() {
            for &y in &values[k..] {
                out.push(Vector3::new(x, y, (x - y) * 0.37));
            }
        }
        out
    }

    /// The same bits, or both NaN (whose payload IEEE-754 leaves open).
    fn same(p: f64, q: f64) -> bool {
        p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan())
    }

    #[test]
    fn v3_of_f64_is_bitwise_nalgebra() {
        let s = samples();
        for a in &s {
            for b in &s {
                let (u, w) = (V3::from(*a), V3::from(*b));
                assert!(same(u.dot(w), a.dot(b)), "{a} · {b}");
                assert!(same(u.norm_squared(), a.norm_squared()), "|{a}|²");
                let (c, d) = (Vector3::from(u.cross(w)), a.cross(b));
                assert!(c.iter().zip(&d).all(|(p, q)| same(*p, *q)), "{a} × {b}");
                let (e, f) = (Vector3::from(u.scale(b.y) - w), a * b.y - b);
                assert!(e.iter().zip(&f).all(|(p, q)| same(*p, *q)), "{a} {b}");
            }
        }
    }

    #[test]
    fn every_lane_is_bitwise_its_f64() {
        let s = samples();
        let pick = |k: usize| s[(k * 7) % s.len()];
        let (a, b) = (
            V3::<Lanes>::gather(pick),
            V3::<Lanes>::gather(|l| pick(l + 3)),
        );
        let lanes = (a.cross(b) + a.scale(a.dot(b).sqrt().div(b.z))).scale(a.x.max(b.y));
        for l in 0..LANES {
            let (u, w) = (V3::from(pick(l)), V3::from(pick(l + 3)));
            let one = (u.cross(w) + u.scale(u.dot(w).sqrt().div(w.z))).scale(u.x.max(w.y));
            let (p, q) = (lanes.lane(l), Vector3::from(one));
            assert!(
                p.iter().zip(&q).all(|(p, q)| same(*p, *q)),
                "lane {l}: {p} vs {q}"
            );
        }
    }
}
