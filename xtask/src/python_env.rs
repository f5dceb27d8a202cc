//! The Python virtual environments that `cargo xtask peer` and `cargo xtask cycles` make
//! under `target/`: made once with the packages a tool needs, from PyPI, and reused.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, anyhow, bail};

/// The Python of the virtual environment in `dir/venv`, made with `packages` (pip
/// requirement strings) unless `import` (a Python import statement) already runs there.
/// `tool` names the command in the messages.
///
/// # Errors
///
/// No python3, no venv module, or a failed install.
pub fn python(dir: &Path, import: &str, packages: &[&str], tool: &str) -> anyhow::Result<PathBuf> {
    let venv = dir.join("venv");
    let py = venv.join("bin/python");
    let ready = Command::new(&py)
        .args(["-c", import])
        .output()
        .is_ok_and(|o| o.status.success());
    if ready {
        return Ok(py);
    }
    eprintln!("{tool}: making a Python environment in {}", venv.display());
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .map_err(|e| {
            anyhow!(
                "cargo xtask {tool} needs python3 ({e}); install Python 3 with venv and pip \
(Debian: apt-get install python3 python3-venv)"
            )
        })?;
    if !made.success() {
        bail!(
            "python3 -m venv failed; install the venv module (Debian: apt-get install python3-venv)"
        );
    }
    let pip = Command::new(venv.join("bin/pip"))
        .args(["install", "--quiet"])
        .args(packages)
        .status()
        .context("cannot run pip")?;
    if !pip.success() {
        bail!(
            "pip install {} failed (it needs PyPI, and a python3 the packages have wheels for: \
bpy 5.0.1 is built for Python 3.11)",
            packages.join(" ")
        );
    }
    Ok(py)
}
