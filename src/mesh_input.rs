//! Reading a mesh file and building its half-edge mesh: the one path every subcommand uses.

use std::path::{Path, PathBuf};

use subtrace_mesh::{BuildOptions, BuildReport, HalfEdgeMesh, TriangleSoup, io};

use crate::exit::CliError;

/// A mesh read from a file and built, with what the reader and the build reported.
#[derive(Debug)]
pub struct LoadedMesh {
    /// The file.
    pub path: PathBuf,
    /// The half-edge mesh.
    pub mesh: HalfEdgeMesh,
    /// What the build repaired.
    pub report: BuildReport,
    /// What the reader saw: file faces, triangulated polygons.
    pub file_faces: usize,
    /// Polygons triangulated by constrained Delaunay triangulation.
    pub polygons_triangulated: usize,
    /// Polygons fanned because they were degenerate.
    pub polygons_fanned: usize,
    /// Seconds spent reading the file.
    pub read_seconds: f64,
    /// Seconds spent building the half-edge mesh.
    pub build_seconds: f64,
}

/// Reads `path` (OBJ or PLY) and builds it.
///
/// # Errors
///
/// A bad-input [`CliError`] naming the file (and line) when it cannot be read or built.
pub fn load_mesh(path: &Path, options: &BuildOptions) -> Result<LoadedMesh, CliError> {
    let t0 = std::time::Instant::now();
    let soup: TriangleSoup = io::read_mesh(path).map_err(CliError::bad_input)?;
    let read_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let (mesh, report) = soup
        .build(options)
        .map_err(|e| CliError::bad_input(anyhow::anyhow!("{}: {e}", path.display())))?;
    let build_seconds = t1.elapsed().as_secs_f64();
    Ok(LoadedMesh {
        path: path.to_path_buf(),
        mesh,
        report,
        file_faces: soup.file_faces,
        polygons_triangulated: soup.polygons_triangulated,
        polygons_fanned: soup.polygons_fanned,
        read_seconds,
        build_seconds,
    })
}
