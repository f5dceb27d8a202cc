//! Where the workspace and its target folder are, and re-running a task from a release
//! build (timings need one).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};

use crate::render_suite::profile;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

/// The target folder (`CARGO_TARGET_DIR` or `target/` in the workspace).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| workspace_root().join("target"), PathBuf::from)
}

/// `cargo`, the one that runs this task where known.
pub fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// From a dev build, re-runs `cargo xtask ARGS` from a release build (timings need one) and
/// returns `true`; from a release build returns `false` and the caller goes on.
///
/// # Errors
///
/// Cargo cannot run, or the release run fails.
pub fn rerun_in_release(args: &[&str]) -> anyhow::Result<bool> {
    if profile() == "release" {
        return Ok(false);
    }
    eprintln!(
        "xtask: re-running from a release build (cargo run --release -p xtask -- {})",
        args.join(" ")
    );
    let status = cargo()
        .args(["run", "--release", "-p", "xtask", "--"])
        .args(args)
        .current_dir(workspace_root())
        .status()
        .context("cannot run cargo")?;
    if !status.success() {
        bail!("the release run failed ({status})");
    }
    Ok(true)
}
