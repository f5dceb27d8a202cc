//! Mesh files: OBJ and PLY in, OBJ and PLY out, chosen by extension, with errors that name
//! the file, the line (OBJ, ascii PLY) and what was expected.
//!
//! ```no_run
//! use subtrace_mesh::io;
//! let soup = io::read_mesh("data/meshes/bunny.obj".as_ref())?;
//! println!("{} triangles", soup.triangles.len());
//! # Ok::<(), io::ReadError>(())
//! ```

mod obj;
mod ply;
pub mod polygon;

use std::fmt;
use std::path::{Path, PathBuf};

use glam::DVec3;

pub use obj::{parse_obj, write_obj};
pub use ply::{FaceProperty, parse_ply, write_ply};

use crate::soup::TriangleSoup;

/// The mesh file formats subtrace reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ (text).
    Obj,
    /// Stanford PLY (ascii or binary in; binary little endian out).
    Ply,
}

impl MeshFormat {
    /// The format named by `path`'s extension (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Self::Obj),
            "ply" => Some(Self::Ply),
            _ => None,
        }
    }
}

/// What went wrong reading a mesh file.
#[derive(Debug, Clone, PartialEq)]
pub enum ReadErrorKind {
    /// The file could not be opened or read.
    Io(String),
    /// The extension is neither `.obj` nor `.ply`.
    UnknownFormat,
    /// The bytes are not text where text was expected.
    NotText(String),
    /// Something else was expected here.
    Expected(String),
    /// A coordinate is NaN or infinite.
    NonFinite(String),
    /// OBJ index 0 (OBJ indices start at 1).
    ZeroIndex,
    /// A face refers to a vertex that does not exist (the index as written).
    IndexOutOfRange {
        /// The index as written in the file.
        index: i64,
        /// How many vertices there are.
        count: usize,
    },
    /// The PLY header is malformed or lacks what a mesh needs.
    Header(String),
    /// The binary PLY payload ends early or is malformed.
    Binary(String),
    /// The file holds no faces.
    NoFaces,
}

impl fmt::Display for ReadErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io(e) => write!(f, "cannot read the file: {e}"),
            Self::UnknownFormat => write!(f, "unknown mesh format: expected a .obj or .ply file"),
            Self::NotText(what) => write!(f, "not a text file: found {what}"),
            Self::Expected(what) => write!(f, "expected {what}"),
            Self::NonFinite(tok) => write!(
                f,
                "non-finite coordinate '{tok}': coordinates must be finite numbers"
            ),
            Self::ZeroIndex => write!(
                f,
                "vertex index 0: OBJ indices start at 1 (or count back from -1)"
            ),
            Self::IndexOutOfRange { index, count } => {
                write!(
                    f,
                    "vertex index {index} is out of range: the file has {count} vertices"
                )
            }
            Self::Header(what) => write!(f, "bad PLY header: {what}"),
            Self::Binary(what) => write!(f, "bad binary PLY data: {what}"),
            Self::NoFaces => write!(f, "the file contains no faces"),
        }
    }
}

/// An error reading a mesh file: the path, the line where known, and what went wrong.
/// Displays as `path:line: message`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// The 1-based line, for text formats.
    pub line: Option<usize>,
    /// What went wrong.
    pub kind: ReadErrorKind,
}

impl ReadError {
    pub(crate) fn at_line(path: &Path, line: usize, kind: ReadErrorKind) -> Self {
        Self {
            path: path.to_path_buf(),
            line: Some(line),
            kind,
        }
    }

    pub(crate) fn whole_file(path: &Path, kind: ReadErrorKind) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            kind,
        }
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: {}", self.path.display(), line, self.kind),
            None => write!(f, "{}: {}", self.path.display(), self.kind),
        }
    }
}

impl std::error::Error for ReadError {}

/// Reads an OBJ or PLY file (by extension) into a triangle soup.
///
/// # Errors
///
/// A [`ReadError`] naming the file and, for text, the line.
pub fn read_mesh(path: &Path) -> Result<TriangleSoup, ReadError> {
    let format = MeshFormat::from_path(path)
        .ok_or_else(|| ReadError::whole_file(path, ReadErrorKind::UnknownFormat))?;
    let bytes = std::fs::read(path)
        .map_err(|e| ReadError::whole_file(path, ReadErrorKind::Io(e.to_string())))?;
    match format {
        MeshFormat::Obj => parse_obj(&bytes, path),
        MeshFormat::Ply => parse_ply(&bytes, path),
    }
}

/// Writes a triangle mesh to `path` as OBJ or binary little-endian PLY (by extension), with
/// per-face integer properties in PLY (OBJ ignores them).
///
/// # Errors
///
/// An unknown extension ([`std::io::ErrorKind::InvalidInput`]) or an I/O error.
pub fn write_mesh(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    face_properties: &[FaceProperty<'_>],
    comment: &str,
) -> std::io::Result<()> {
    let format = MeshFormat::from_path(path).ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{}: unknown mesh format: expected a .obj or .ply file",
                path.display()
            ),
        )
    })?;
    let file = std::fs::File::create(path)?;
    let mut out = std::io::BufWriter::new(file);
    match format {
        MeshFormat::Obj => write_obj(&mut out, positions, triangles.iter().copied(), comment)?,
        MeshFormat::Ply => write_ply(&mut out, positions, triangles, face_properties, comment)?,
    }
    use std::io::Write;
    out.flush()
}

/// Writes a tessellation (as subdivision makes one) to `path` as OBJ or binary PLY (by
/// extension): its positions and triangles, and in PLY the per-face `level` (the
/// subdivision level each triangle comes from) and `base` (the base triangle it descends
/// from) properties.
///
/// # Errors
///
/// As [`write_mesh`].
///
/// # Panics
///
/// If `levels` or `base` is not one entry per triangle.
pub fn write_tessellation(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    levels: &[u8],
    base: &[u32],
    comment: &str,
) -> std::io::Result<()> {
    assert_eq!(levels.len(), triangles.len(), "one level per triangle");
    assert_eq!(
        base.len(),
        triangles.len(),
        "one base triangle per triangle"
    );
    let levels: Vec<i32> = levels.iter().map(|&l| i32::from(l)).collect();
    let base: Vec<i32> = base.iter().map(|&b| b as i32).collect();
    let props = [
        FaceProperty {
            name: "level",
            values: &levels,
        },
        FaceProperty {
            name: "base",
            values: &base,
        },
    ];
    write_mesh(path, positions, triangles, &props, comment)
}
