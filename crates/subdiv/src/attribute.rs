//! The per-vertex attribute trait: what refinement needs to interpolate a value with masks.

use glam::{DVec2, DVec3, Vec2, Vec3};

/// A per-vertex value that masks can combine: positions (f64 or f32), colours, UVs.
///
/// Weights are always `f64`; an `f32` attribute rounds each product.
pub trait Attribute: Copy + Send + Sync {
    /// The additive zero.
    fn zero() -> Self;
    /// `self + w * other`.
    fn add_scaled(self, other: Self, w: f64) -> Self;
}

/// `Attribute` for a type with `+` and `* scalar`, the weight cast to the scalar type.
macro_rules! attribute_by_ops {
    ($($t:ty => $zero:expr, $scalar:ty);* $(;)?) => {$(
        impl Attribute for $t {
            #[inline]
            fn zero() -> Self {
                $zero
            }
            #[inline]
            fn add_scaled(self, other: Self, w: f64) -> Self {
                self + other * (w as $scalar)
            }
        }
    )*};
}

attribute_by_ops! {
    f64 => 0.0, f64;
    f32 => 0.0, f32;
    DVec3 => DVec3::ZERO, f64;
    Vec3 => Vec3::ZERO, f32;
    DVec2 => DVec2::ZERO, f64;
    Vec2 => Vec2::ZERO, f32;
}

impl<const N: usize> Attribute for [f32; N] {
    #[inline]
    fn zero() -> Self {
        [0.0; N]
    }
    #[inline]
    fn add_scaled(mut self, other: Self, w: f64) -> Self {
        for (a, b) in self.iter_mut().zip(other) {
            *a += w as f32 * b;
        }
        self
    }
}

impl<const N: usize> Attribute for [f64; N] {
    #[inline]
    fn zero() -> Self {
        [0.0; N]
    }
    #[inline]
    fn add_scaled(mut self, other: Self, w: f64) -> Self {
        for (a, b) in self.iter_mut().zip(other) {
            *a += w * b;
        }
        self
    }
}
