//! The lane float: the arithmetic a lane integrates in, f64 (the reference)
//! or f32 (the width the GPU kernel runs everywhere). Sealed: the
//! integrator's tolerances are written for these two types only.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// f32 or f64: what the model functions and the integrator compute in.
/// Values come in and go out through f64 ([`Real::from_f64`],
/// [`Real::to_f64`]), so results stay f64 whatever the lanes ran in.
pub trait Real:
    sealed::Sealed
    + Copy
    + Debug
    + Default
    + PartialOrd
    + Send
    + Sync
    + bytemuck::Pod
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + MulAssign
    + DivAssign
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The machine epsilon (1 ulp at 1).
    const EPSILON: Self;
    /// The smallest positive normal number.
    const MIN_POSITIVE: Self;

    /// `v` rounded to this width (exact for f64).
    fn from_f64(v: f64) -> Self;
    /// This value in f64 (exact).
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// sqrt(self^2 + other^2) without undue overflow.
    fn hypot(self, other: Self) -> Self;
    /// The smaller of the two (the other one if one is NaN).
    fn min(self, other: Self) -> Self;
    /// The larger of the two (the other one if one is NaN).
    fn max(self, other: Self) -> Self;
    /// Neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

macro_rules! impl_real {
    ($t:ident) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const EPSILON: Self = $t::EPSILON;
            const MIN_POSITIVE: Self = $t::MIN_POSITIVE;

            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                f64::from(self)
            }
            forward!($t: sqrt, cos, sin, abs; hypot, min, max);
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
        }
    };
}

/// The methods that are the float type's own of the same name: unary, then
/// binary.
macro_rules! forward {
    ($t:ident: $($unary:ident),*; $($binary:ident),*) => {
        $(
            #[inline(always)]
            fn $unary(self) -> Self {
                $t::$unary(self)
            }
        )*
        $(
            #[inline(always)]
            fn $binary(self, other: Self) -> Self {
                $t::$binary(self, other)
            }
        )*
    };
}

impl_real!(f32);
impl_real!(f64);
