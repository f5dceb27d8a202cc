//! Writing output files safely: never onto an input, never over an existing file unless
//! asked, and atomically (a temporary file in the same folder, then a rename), so a failed
//! or interrupted write leaves no half-written file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// Checks that `out` may be written: it is not one of `inputs` (compared after resolving
/// links), and it does not exist unless `force`.
///
/// # Errors
///
/// Why `out` may not be written.
pub fn check_output(out: &Path, inputs: &[&Path], force: bool) -> anyhow::Result<()> {
    let resolved = |p: &Path| std::fs::canonicalize(p).ok();
    if let Some(o) = resolved(out) {
        for input in inputs {
            if resolved(input).as_ref() == Some(&o) {
                bail!("{}: refusing to write over the input file", out.display());
            }
        }
        if !force {
            bail!(
                "{}: the file exists; pass --force to replace it",
                out.display()
            );
        }
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        bail!(
            "{}: the folder {} does not exist",
            out.display(),
            parent.display()
        );
    }
    Ok(())
}

/// Writes `out` by calling `write` on a temporary file beside it, then renaming it into
/// place. The temporary file is removed if `write` fails.
///
/// # Errors
///
/// The error of `write`, or of creating, flushing or renaming the file.
pub fn write_atomically(
    out: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let tmp = temporary_path(out);
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, out).with_context(|| {
            format!(
                "{}: cannot move the finished file into place",
                out.display()
            )
        })
    });
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// Writes bytes to `out` atomically (see [`write_atomically`]).
///
/// # Errors
///
/// As [`write_atomically`].
pub fn write_bytes_atomically(out: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomically(out, |tmp| {
        let mut f = std::fs::File::create(tmp)
            .with_context(|| format!("{}: cannot create", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("{}: cannot write", tmp.display()))?;
        f.sync_all().ok();
        Ok(())
    })
}

/// `dir/.name.subtrace-tmp-PID.ext`: hidden, unique per process, same folder (so the
/// rename is atomic), same extension (so writers that go by extension still work).
fn temporary_path(out: &Path) -> PathBuf {
    let name = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    out.with_file_name(format!(".{name}.subtrace-tmp-{}{ext}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_inputs_and_existing_files_and_cleans_up_on_failure() {
        let dir = std::env::temp_dir().join(format!("subtrace-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input = dir.join("in.obj");
        std::fs::write(&input, "x").unwrap();
        assert!(check_output(&input, &[&input], true).is_err());
        assert!(check_output(&input, &[], false).is_err());
        assert!(check_output(&input, &[], true).is_ok());
        let out = dir.join("out.obj");
        assert!(check_output(&out, &[&input], false).is_ok());
        assert!(check_output(&dir.join("missing/out.obj"), &[], false).is_err());
        let failed = write_atomically(&out, |tmp| {
            std::fs::write(tmp, "partial")?;
            anyhow::bail!("disk full")
        });
        assert!(failed.is_err() && !out.exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "no temporary left behind"
        );
        write_bytes_atomically(&out, b"done").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"done");
        std::fs::remove_dir_all(&dir).ok();
    }
}
