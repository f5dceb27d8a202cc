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
}

/// Reads `path` (OBJ or PLY) and builds it.
///
/// # Errors
///
/// A bad-input [`CliError`] naming the file (and line) when it cannot be read or built.
pub fn load_mesh(path: &Path, options: &BuildOptions) -> Result<LoadedMesh, CliError> {
    let soup: TriangleSoup = io::read_mesh(path).map_err(CliError::bad_input)?;
    let (mesh, report) = soup
        .build(options)
        .map_err(|e| CliError::bad_input(anyhow::anyhow!("{}: {e}", path.display())))?;
    Ok(LoadedMesh {
        path: path.to_path_buf(),
        mesh,
        report,
        file_faces: soup.file_faces,
        polygons_triangulated: soup.polygons_triangulated,
        polygons_fanned: soup.polygons_fanned,
    })
}
