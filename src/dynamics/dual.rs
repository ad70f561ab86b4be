//! A dense forward-mode dual number with `M` directions, `[f64; M]` tangent, for the
//! derivative passes of the generic (`Real`) code.
//!
//! num-dual's `DualSVec64<M>` keeps its tangent in an `Option<SVector>`: every operation
//! branches on it and moves the value through the option. [`Fwd`] is a plain `Copy` struct
//! whose tangent loops the compiler unrolls and vectorises; it implements
//! [`num_dual::DualNum`], so every `T: Real` function runs on it unchanged. The value part of
//! every operation is computed as num-dual computes it (division as `a · (1/b)`, the same
//! chain-rule factors), so values agree with the `DualSVec64` and `f64` paths.

use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FloatConst, FromPrimitive, Inv, Num, One, Signed, Zero};
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// A value and its derivatives along `M` directions (units: the value's per unit of each
/// seeded input).
#[derive(Clone, Copy, Debug)]
pub struct Fwd<const M: usize> {
    /// The value.
    pub re: f64,
    /// ∂value/∂(direction i), i in `0..M`.
    pub eps: [f64; M],
}

impl<const M: usize> Fwd<M> {
    /// A constant (all derivatives zero).
    #[inline]
    pub const fn constant(re: f64) -> Self {
        Fwd { re, eps: [0.0; M] }
    }

    /// The input seeded as direction `i` (derivative 1 along it, 0 along the others).
    #[inline]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut eps = [0.0; M];
        eps[i] = 1.0;
        Fwd { re, eps }
    }

    /// f(self) with f(re) = `f0` and f'(re) = `f1`.
    #[inline]
    fn chain(&self, f0: f64, f1: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= f1;
        }
        Fwd { re: f0, eps }
    }
}

#[inline]
fn add<const M: usize>(a: &Fwd<M>, b: &Fwd<M>) -> Fwd<M> {
    let mut eps = a.eps;
    for (e, y) in eps.iter_mut().zip(&b.eps) {
        *e += *y;
    }
    Fwd {
        re: a.re + b.re,
        eps,
    }
}

#[inline]
fn sub<const M: usize>(a: &Fwd<M>, b: &Fwd<M>) -> Fwd<M> {
    let mut eps = a.eps;
    for (e, y) in eps.iter_mut().zip(&b.eps) {
        *e -= *y;
    }
    Fwd {
        re: a.re - b.re,
        eps,
    }
}

#[inline]
#[allow(clippy::needless_range_loop)]
fn mul<const M: usize>(a: &Fwd<M>, b: &Fwd<M>) -> Fwd<M> {
    let mut eps = [0.0; M];
    for i in 0..M {
        eps[i] = a.eps[i] * b.re + b.eps[i] * a.re;
    }
    Fwd {
        re: a.re * b.re,
        eps,
    }
}

#[inline]
#[allow(clippy::needless_range_loop)]
fn div<const M: usize>(a: &Fwd<M>, b: &Fwd<M>) -> Fwd<M> {
    let inv = b.re.recip();
    let inv2 = inv * inv;
    let mut eps = [0.0; M];
    for i in 0..M {
        eps[i] = (a.eps[i] * b.re - b.eps[i] * a.re) * inv2;
    }
    Fwd {
        re: a.re * inv,
        eps,
    }
}

/// Remainder a mod b: derivative a' − trunc(a/b)·b' (piecewise).
#[inline]
fn rem<const M: usize>(a: &Fwd<M>, b: &Fwd<M>) -> Fwd<M> {
    let k = (a.re / b.re).trunc();
    let mut eps = a.eps;
    for (e, y) in eps.iter_mut().zip(&b.eps) {
        *e -= k * *y;
    }
    Fwd {
        re: a.re % b.re,
        eps,
    }
}

macro_rules! binop {
    ($tr:ident, $m:ident, $f:ident, $atr:ident, $am:ident) => {
        impl<const M: usize> $tr for Fwd<M> {
            type Output = Fwd<M>;
            #[inline]
            fn $m(self, o: Fwd<M>) -> Fwd<M> {
                $f(&self, &o)
            }
        }
        impl<const M: usize> $tr<&Fwd<M>> for Fwd<M> {
            type Output = Fwd<M>;
            #[inline]
            fn $m(self, o: &Fwd<M>) -> Fwd<M> {
                $f(&self, o)
            }
        }
        impl<const M: usize> $tr<&Fwd<M>> for &Fwd<M> {
            type Output = Fwd<M>;
            #[inline]
            fn $m(self, o: &Fwd<M>) -> Fwd<M> {
                $f(self, o)
            }
        }
        impl<const M: usize> $tr<Fwd<M>> for &Fwd<M> {
            type Output = Fwd<M>;
            #[inline]
            fn $m(self, o: Fwd<M>) -> Fwd<M> {
                $f(self, &o)
            }
        }
        impl<const M: usize> $atr for Fwd<M> {
            #[inline]
            fn $am(&mut self, o: Fwd<M>) {
                *self = $f(self, &o);
            }
        }
        impl<const M: usize> $atr<&Fwd<M>> for Fwd<M> {
            #[inline]
            fn $am(&mut self, o: &Fwd<M>) {
                *self = $f(self, o);
            }
        }
    };
}

binop!(Add, add, add, AddAssign, add_assign);
binop!(Sub, sub, sub, SubAssign, sub_assign);
binop!(Mul, mul, mul, MulAssign, mul_assign);
binop!(Div, div, div, DivAssign, div_assign);
binop!(Rem, rem, rem, RemAssign, rem_assign);

// Operations with a plain f64, as num-dual does them (scaling the tangent by the number).
impl<const M: usize> AddAssign<f64> for Fwd<M> {
    #[inline]
    fn add_assign(&mut self, o: f64) {
        self.re += o;
    }
}
impl<const M: usize> SubAssign<f64> for Fwd<M> {
    #[inline]
    fn sub_assign(&mut self, o: f64) {
        self.re -= o;
    }
}
impl<const M: usize> MulAssign<f64> for Fwd<M> {
    #[inline]
    fn mul_assign(&mut self, o: f64) {
        self.re *= o;
        for e in &mut self.eps {
            *e *= o;
        }
    }
}
impl<const M: usize> DivAssign<f64> for Fwd<M> {
    #[inline]
    fn div_assign(&mut self, o: f64) {
        self.re /= o;
        for e in &mut self.eps {
            *e /= o;
        }
    }
}
impl<const M: usize> RemAssign<f64> for Fwd<M> {
    #[inline]
    fn rem_assign(&mut self, o: f64) {
        self.re %= o;
    }
}
macro_rules! scalar_op {
    ($tr:ident, $m:ident, $am:ident) => {
        impl<const M: usize> $tr<f64> for Fwd<M> {
            type Output = Fwd<M>;
            #[inline]
            fn $m(mut self, o: f64) -> Fwd<M> {
                self.$am(o);
                self
            }
        }
    };
}
scalar_op!(Add, add, add_assign);
scalar_op!(Sub, sub, sub_assign);
scalar_op!(Mul, mul, mul_assign);
scalar_op!(Div, div, div_assign);
scalar_op!(Rem, rem, rem_assign);

impl<const M: usize> Neg for Fwd<M> {
    type Output = Fwd<M>;
    #[inline]
    fn neg(self) -> Fwd<M> {
        let mut eps = self.eps;
        for e in &mut eps {
            *e = -*e;
        }
        Fwd { re: -self.re, eps }
    }
}
impl<const M: usize> Neg for &Fwd<M> {
    type Output = Fwd<M>;
    #[inline]
    fn neg(self) -> Fwd<M> {
        -*self
    }
}

impl<const M: usize> From<f64> for Fwd<M> {
    #[inline]
    fn from(re: f64) -> Self {
        Fwd::constant(re)
    }
}

impl<const M: usize> Zero for Fwd<M> {
    #[inline]
    fn zero() -> Self {
        Fwd::constant(0.0)
    }
    #[inline]
    fn is_zero(&self) -> bool {
        self.re.is_zero()
    }
}

impl<const M: usize> One for Fwd<M> {
    #[inline]
    fn one() -> Self {
        Fwd::constant(1.0)
    }
    #[inline]
    fn is_one(&self) -> bool {
        self.re.is_one()
    }
}

impl<const M: usize> Num for Fwd<M> {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Fwd::constant)
    }
}

impl<const M: usize> Signed for Fwd<M> {
    #[inline]
    fn abs(&self) -> Self {
        if self.is_positive() {
            *self
        } else {
            -*self
        }
    }
    #[inline]
    fn abs_sub(&self, other: &Self) -> Self {
        if self.re > other.re {
            *self - *other
        } else {
            Self::zero()
        }
    }
    #[inline]
    fn signum(&self) -> Self {
        if self.is_positive() {
            Self::one()
        } else if self.is_zero() {
            Self::zero()
        } else {
            -Self::one()
        }
    }
    #[inline]
    fn is_positive(&self) -> bool {
        Signed::is_positive(&self.re)
    }
    #[inline]
    fn is_negative(&self) -> bool {
        Signed::is_negative(&self.re)
    }
}

impl<const M: usize> Inv for Fwd<M> {
    type Output = Self;
    #[inline]
    fn inv(self) -> Self {
        self.recip()
    }
}

impl<const M: usize> Sum for Fwd<M> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::zero(), |a, b| a + b)
    }
}
impl<'a, const M: usize> Sum<&'a Fwd<M>> for Fwd<M> {
    fn sum<I: Iterator<Item = &'a Fwd<M>>>(iter: I) -> Self {
        iter.fold(Self::zero(), |a, b| a + b)
    }
}
impl<const M: usize> Product for Fwd<M> {
    fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Self::one(), |a, b| a * b)
    }
}
impl<'a, const M: usize> Product<&'a Fwd<M>> for Fwd<M> {
    fn product<I: Iterator<Item = &'a Fwd<M>>>(iter: I) -> Self {
        iter.fold(Self::one(), |a, b| a * b)
    }
}

impl<const M: usize> FromPrimitive for Fwd<M> {
    fn from_i64(n: i64) -> Option<Self> {
        f64::from_i64(n).map(Fwd::constant)
    }
    fn from_u64(n: u64) -> Option<Self> {
        f64::from_u64(n).map(Fwd::constant)
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Fwd::constant(n))
    }
}

impl<const M: usize> DualStruct for Fwd<M> {
    type Real = f64;
    type Inner = f64;
    #[inline]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline]
    fn from_inner(inner: &f64) -> Self {
        Fwd::constant(*inner)
    }
}

impl<const M: usize> Mappable<Self> for Fwd<M> {
    type Output<O> = O;
    #[inline]
    fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
        g(self)
    }
}

impl<const M: usize> fmt::Display for Fwd<M> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} + {:?}ε", self.re, self.eps)
    }
}

/// Comparisons look at the value only (as num-dual's), so code branches as on `f64`.
impl<const M: usize> PartialEq for Fwd<M> {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        self.re == other.re
    }
}
impl<const M: usize> PartialEq<f64> for Fwd<M> {
    #[inline]
    fn eq(&self, other: &f64) -> bool {
        self.re == *other
    }
}
impl<const M: usize> PartialOrd for Fwd<M> {
    #[inline]
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.re.partial_cmp(&other.re)
    }
}
impl<const M: usize> PartialOrd<f64> for Fwd<M> {
    #[inline]
    fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
        self.re.partial_cmp(other)
    }
}

impl<const M: usize> DualNum for Fwd<M> {
    type Primitive = f64;
    const NDERIV: usize = 1;
    type InnerDual = f64;

    #[inline]
    fn from_re(re: f64) -> Self {
        Fwd::constant(re)
    }
    #[inline]
    fn scale(self, factor: &f64) -> Self {
        self * *factor
    }
    #[inline]
    fn recip(&self) -> Self {
        let r = self.re.recip();
        self.chain(r, -r * r)
    }
    #[inline]
    fn powi(&self, n: i32) -> Self {
        match n {
            0 => Self::one(),
            1 => *self,
            2 => *self * *self,
            _ => {
                let p3 = self.re.powi(n - 3);
                let x = self.re;
                self.chain(p3 * x * x * x, p3 * x * x * f64::from(n))
            }
        }
    }
    #[inline]
    fn powf(&self, n: f64) -> Self {
        if n == 0.0 {
            Self::one()
        } else if n == 1.0 {
            *self
        } else if (n - 2.0).abs() < f64::EPSILON {
            *self * *self
        } else {
            let p3 = self.re.powf(n - 3.0);
            let x = self.re;
            self.chain(p3 * x * x * x, p3 * x * x * n)
        }
    }
    #[inline]
    fn sqrt(&self) -> Self {
        let rec = self.re.recip();
        let f0 = self.re.sqrt();
        self.chain(f0, f0 * rec * 0.5)
    }
    #[inline]
    fn cbrt(&self) -> Self {
        let rec = self.re.recip();
        let f0 = self.re.cbrt();
        self.chain(f0, f0 * rec * (1.0 / 3.0))
    }
    #[inline]
    fn exp(&self) -> Self {
        let f = self.re.exp();
        self.chain(f, f)
    }
    #[inline]
    fn exp2(&self) -> Self {
        let f = self.re.exp2();
        self.chain(f, f * std::f64::consts::LN_2)
    }
    #[inline]
    fn exp_m1(&self) -> Self {
        self.chain(self.re.exp_m1(), self.re.exp())
    }
    #[inline]
    fn ln(&self) -> Self {
        self.chain(self.re.ln(), self.re.recip())
    }
    #[inline]
    fn log(&self, base: f64) -> Self {
        self.chain(self.re.log(base), self.re.recip() / base.ln())
    }
    #[inline]
    fn log2(&self) -> Self {
        self.chain(self.re.log2(), self.re.recip() / std::f64::consts::LN_2)
    }
    #[inline]
    fn log10(&self) -> Self {
        self.chain(self.re.log10(), self.re.recip() / std::f64::consts::LN_10)
    }
    #[inline]
    fn ln_1p(&self) -> Self {
        self.chain(self.re.ln_1p(), (self.re + 1.0).recip())
    }
    #[inline]
    fn sin(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    #[inline]
    fn cos(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    #[inline]
    fn tan(&self) -> Self {
        let (s, c) = self.sin_cos();
        s / c
    }
    #[inline]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline]
    fn asin(&self) -> Self {
        let rec = (1.0 - self.re * self.re).recip();
        self.chain(self.re.asin(), rec.sqrt())
    }
    #[inline]
    fn acos(&self) -> Self {
        let rec = (1.0 - self.re * self.re).recip();
        self.chain(self.re.acos(), -rec.sqrt())
    }
    #[inline]
    fn atan(&self) -> Self {
        let rec = (1.0 + self.re * self.re).recip();
        self.chain(self.re.atan(), rec)
    }
    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let mut r = (*self / other).atan();
        r.re = self.re.atan2(other.re);
        r
    }
    #[inline]
    fn sinh(&self) -> Self {
        self.chain(self.re.sinh(), self.re.cosh())
    }
    #[inline]
    fn cosh(&self) -> Self {
        self.chain(self.re.cosh(), self.re.sinh())
    }
    #[inline]
    fn tanh(&self) -> Self {
        self.sinh() / self.cosh()
    }
    #[inline]
    fn asinh(&self) -> Self {
        let rec = (1.0 + self.re * self.re).recip();
        self.chain(self.re.asinh(), rec.sqrt())
    }
    #[inline]
    fn acosh(&self) -> Self {
        let rec = (self.re * self.re - 1.0).recip();
        self.chain(self.re.acosh(), rec.sqrt())
    }
    #[inline]
    fn atanh(&self) -> Self {
        let rec = (1.0 - self.re * self.re).recip();
        self.chain(self.re.atanh(), rec)
    }
    fn sph_j0(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            Self::one() - *self * *self / 6.0
        } else {
            self.sin() / *self
        }
    }
    fn sph_j1(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            *self / 3.0
        } else {
            let (s, c) = self.sin_cos();
            (s - *self * c) / (*self * *self)
        }
    }
    fn sph_j2(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            *self * *self / 15.0
        } else {
            let (s, c) = self.sin_cos();
            let s2 = *self * *self;
            ((s - *self * c) * 3.0 - s2 * s) / (s2 * *self)
        }
    }
}

/// Not used by the library; keeps `FloatConst` available to generic code that asks for it.
impl<const M: usize> FloatConst for Fwd<M> {
    fn E() -> Self {
        f64::E().into()
    }
    fn FRAC_1_PI() -> Self {
        f64::FRAC_1_PI().into()
    }
    fn FRAC_1_SQRT_2() -> Self {
        f64::FRAC_1_SQRT_2().into()
    }
    fn FRAC_2_PI() -> Self {
        f64::FRAC_2_PI().into()
    }
    fn FRAC_2_SQRT_PI() -> Self {
        f64::FRAC_2_SQRT_PI().into()
    }
    fn FRAC_PI_2() -> Self {
        f64::FRAC_PI_2().into()
    }
    fn FRAC_PI_3() -> Self {
        f64::FRAC_PI_3().into()
    }
    fn FRAC_PI_4() -> Self {
        f64::FRAC_PI_4().into()
    }
    fn FRAC_PI_6() -> Self {
        f64::FRAC_PI_6().into()
    }
    fn FRAC_PI_8() -> Self {
        f64::FRAC_PI_8().into()
    }
    fn LN_10() -> Self {
        f64::LN_10().into()
    }
    fn LN_2() -> Self {
        f64::LN_2().into()
    }
    fn LOG10_E() -> Self {
        f64::LOG10_E().into()
    }
    fn LOG2_E() -> Self {
        f64::LOG2_E().into()
    }
    fn PI() -> Self {
        f64::PI().into()
    }
    fn SQRT_2() -> Self {
        f64::SQRT_2().into()
    }
}
