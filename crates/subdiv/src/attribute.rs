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

impl Attribute for f64 {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w * other
    }
}

impl Attribute for f32 {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w as f32 * other
    }
}

impl Attribute for DVec3 {
    #[inline]
    fn zero() -> Self {
        DVec3::ZERO
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w * other
    }
}

impl Attribute for Vec3 {
    #[inline]
    fn zero() -> Self {
        Vec3::ZERO
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w as f32 * other
    }
}

impl Attribute for DVec2 {
    #[inline]
    fn zero() -> Self {
        DVec2::ZERO
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w * other
    }
}

impl Attribute for Vec2 {
    #[inline]
    fn zero() -> Self {
        Vec2::ZERO
    }
    #[inline]
    fn add_scaled(self, other: Self, w: f64) -> Self {
        self + w as f32 * other
    }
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
