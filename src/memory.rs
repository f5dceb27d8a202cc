//! The memory budget: how much a single job may plan to allocate before it refuses (the
//! film and uniform subdivision, up front) or stops refining (adaptive subdivision, as it
//! goes), and the estimates it is checked with.

/// The environment variable that sets the budget in MiB (a positive integer; anything else
/// is ignored), for machines shared with other work and for tests.
pub const BUDGET_VARIABLE: &str = "SUBTRACE_MEMORY_BUDGET_MIB";

/// The budget: [`BUDGET_VARIABLE`] if set, otherwise a quarter of the machine's physical
/// memory (from `/proc/meminfo`), or 4 GiB where that cannot be read.
pub fn default_budget_bytes() -> u64 {
    if let Some(mib) = budget_variable_mib() {
        return mib.saturating_mul(1 << 20);
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    total.map_or(4 << 30, |t| t / 4)
}

/// What a render holds besides what it plans (its code, thread stacks, the allocator's
/// arenas; a large input mesh is not counted), kept out of every budget: 16 MiB. Measured:
/// 5.7 MB peak resident for a whole render of `figure1.toml` at 32×24 (`/usr/bin/time
/// -v`, two threads). Without it, small budgets were passed (`knot.toml` at 640×480 under
/// 80 MiB peaked at 85 MB of 84).
pub const PROCESS_BYTES: u64 = 16 << 20;

/// The occlusion bounds' bytes per pixel (a pixel's bound and the nearest first hit of its
/// rays, 32 bits each; `subtrace_render::DepthBounds`), counted with the film when
/// adaptive refinement culls what lies behind the first surface.
pub const OCCLUSION_BYTES_PER_PIXEL: u64 = 8;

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
/// tessellation, the render mesh and the BVH build (the film is counted on its own), with
/// headroom: 280 bytes. Measured on the full render suite at 1920×1080 (`cargo xtask
/// render-suite --suite full`, peak heap less the 103 MiB of film): 185 bytes for
/// `default.toml` at level 5 (3.76 M triangles), 205 for `mech.toml` at level 5 (10.4 M),
/// 191 for `cube-blob.toml` at level 9, 196 for the butterfly `knot.toml` at level 5, 195
/// for `field.toml` at level 3 (6.57 M); and in peak resident set (`subtrace render`,
/// release, budget raised): 184 for `field.toml` at level 4 (26.3 M triangles, 4936 MB
/// with the film), 173 for `fandisk.toml` at level 6 (53.0 M, 9177 MB). (Before the BVH
/// was built in groups it was 456, and this was 500.)
pub const UNIFORM_RENDER_BYTES_PER_TRIANGLE: u64 = 280;

/// Estimated peak bytes of rendering `faces` triangles uniformly subdivided to `levels`.
pub fn uniform_render_estimate_bytes(faces: usize, levels: u32) -> u64 {
    (faces as u64)
        .saturating_mul(1u64.checked_shl(2 * levels).unwrap_or(u64::MAX))
        .saturating_mul(UNIFORM_RENDER_BYTES_PER_TRIANGLE)
}

/// The peak memory of an adaptive render per output triangle: the hierarchy, the
/// tessellation, the render mesh and the BVH build (the film, [`PROCESS_BYTES`] and the
/// occlusion bounds are counted on their own), with
/// headroom: 320 bytes. Measured with `subtrace render SCENE --set output.width=1920 --set
/// output.height=1080 --set subdivision.criterion=paper` (release, budget raised with
/// `SUBTRACE_MEMORY_BUDGET_MIB=16000`), peak resident set less the 114 MB of film:
/// `bunny.toml` 12.95 M triangles in 2625 MB, 194 bytes; `mech.toml` 20.06 M in 4297 MB,
/// 208 bytes; `knot.toml` (butterfly) 1.40 M in 479 MB, 260 bytes (a fixed part of the
/// process weighs more at this size); `default.toml` 6.22 M in 1196–1288 MB, 174–189
/// bytes. (Before the BVH was built in groups it was 413–458 bytes, and this was 500.)
/// Again on 2026-12-22, two threads, budget 20000 MiB: every shipped scene at that size
/// and criterion peaked at 146–173 bytes less the film (`field.toml` the most), the bunny
/// at 3840×2160 (50.9 M) at 160; but small renders with the error criterion weigh more a
/// triangle (`knot.toml` at 640×480, 256 k triangles: about 290 bytes above the film and
/// the process), so the headroom stays.
pub const ADAPTIVE_RENDER_BYTES_PER_TRIANGLE: u64 = 320;

/// Stitching makes more triangles than leaves (a leaf with hanging vertices becomes two to
/// four): refinement plans each leaf at this many bytes, 1.2 output triangles per leaf
/// (measured: 1.005 on `bunny.toml` at 1920×1080, 12.885 M leaves and 12.948 M triangles;
/// 1.007 on `cube-blob.toml` at 320×240 when the budget stops it).
pub const ADAPTIVE_RENDER_BYTES_PER_LEAF: u64 = ADAPTIVE_RENDER_BYTES_PER_TRIANGLE * 6 / 5;

/// The most leaves adaptive refinement may make within `bytes`.
pub fn adaptive_leaves_within(bytes: u64) -> usize {
    usize::try_from(bytes / ADAPTIVE_RENDER_BYTES_PER_LEAF).unwrap_or(usize::MAX)
}

/// Where the budget comes from, for messages: "set by SUBTRACE_MEMORY_BUDGET_MIB" or "a
/// quarter of this machine's memory".
pub fn budget_origin() -> &'static str {
    if budget_variable_mib().is_some() {
        "set by SUBTRACE_MEMORY_BUDGET_MIB"
    } else {
        "a quarter of this machine's memory; SUBTRACE_MEMORY_BUDGET_MIB sets another"
    }
}

/// [`BUDGET_VARIABLE`]'s budget in MiB, if it is set to a positive integer.
fn budget_variable_mib() -> Option<u64> {
    std::env::var(BUDGET_VARIABLE)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .filter(|&m| m > 0)
}

/// `bytes` for messages: in GiB to a tenth from 1 GiB up, else in whole MiB (a budget of
/// 40 MiB reads "40 MiB", not "0.0 GiB").
pub fn size_text(bytes: u64) -> String {
    if bytes >= 1 << 30 {
        format!("{:.1} GiB", bytes as f64 / f64::from(1u32 << 30))
    } else {
        format!("{} MiB", (bytes + (1 << 19)) >> 20)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_in_mib_below_a_gib_and_in_gib_above() {
        assert_eq!(size_text(40 << 20), "40 MiB");
        assert_eq!(size_text((40 << 20) + (1 << 19)), "41 MiB");
        assert_eq!(size_text((1 << 30) - 1), "1024 MiB");
        assert_eq!(size_text(1 << 30), "1.0 GiB");
        assert_eq!(size_text(6_319_033_344), "5.9 GiB");
    }
}
