//! The memory budget: how much a single job may plan to allocate before it refuses.

/// A quarter of the machine's physical memory (from `/proc/meminfo`), or 4 GiB where that
/// cannot be read.
pub fn default_budget_bytes() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    total.map_or(4 << 30, |t| t / 4)
}

/// The peak memory of uniform subdivision (all levels kept, positions in f64) per output
/// triangle, with headroom: 100 bytes. Measured: 77 bytes (peak RSS 289 MB for the bunny at
/// level 5, 3.76M triangles, `examples/uniform_loop`), plus the output's positions.
pub const UNIFORM_BYTES_PER_TRIANGLE: u64 = 100;

/// Estimated peak bytes of uniform subdivision of `faces` triangles to `levels`.
pub fn uniform_estimate_bytes(faces: usize, levels: u32) -> u64 {
    (faces as u64)
        .saturating_mul(1u64.checked_shl(2 * levels).unwrap_or(u64::MAX))
        .saturating_mul(UNIFORM_BYTES_PER_TRIANGLE)
}

/// The peak memory of a whole uniform *render* per output triangle: subdivision, the
/// tessellation, the render mesh and the BVH build, with headroom: 500 bytes. Measured on
/// `data/scenes/bunny.toml` in uniform mode at level 5 (3.76 M triangles): peak heap 456
/// bytes per triangle (1637 MiB, `cargo xtask render-suite`), peak RSS 387 (1455 MB,
/// `subtrace render`, release); the BVH build is most of it.
pub const UNIFORM_RENDER_BYTES_PER_TRIANGLE: u64 = 500;

/// Estimated peak bytes of rendering `faces` triangles uniformly subdivided to `levels`.
pub fn uniform_render_estimate_bytes(faces: usize, levels: u32) -> u64 {
    (faces as u64)
        .saturating_mul(1u64.checked_shl(2 * levels).unwrap_or(u64::MAX))
        .saturating_mul(UNIFORM_RENDER_BYTES_PER_TRIANGLE)
}
