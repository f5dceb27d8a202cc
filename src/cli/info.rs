//! `subtrace info MESH`: what a mesh is made of, for people (text) and machines (`--json`).

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;
use serde::Serialize;
use subtrace_mesh::BuildOptions;

use crate::exit::CliError;
use crate::mesh_input::{LoadedMesh, load_mesh};

/// Arguments of `subtrace info`.
#[derive(Debug, Args)]
#[command(
    after_help = "Reads OBJ or PLY (by extension). Exit codes: 0 done, 1 failure, 2 bad usage or an unreadable mesh."
)]
pub struct InfoArgs {
    /// The mesh file (.obj or .ply).
    pub mesh: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Do not merge vertices with bit-identical positions.
    #[arg(long)]
    pub no_weld: bool,
}

/// One connected component.
#[derive(Debug, Serialize)]
pub struct ComponentInfo {
    /// Faces.
    pub faces: usize,
    /// Vertices.
    pub vertices: usize,
    /// Edges.
    pub edges: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// `V − E + F`.
    pub euler_characteristic: i64,
    /// Genus of the surface.
    pub genus: i64,
}

/// Everything `subtrace info` reports.
#[derive(Debug, Serialize)]
pub struct MeshInfo {
    /// The file.
    pub path: String,
    /// Faces in the file (before n-gons were triangulated).
    pub file_faces: usize,
    /// Polygons triangulated (constrained Delaunay).
    pub polygons_triangulated: usize,
    /// Polygons fanned because they were degenerate.
    pub polygons_fanned: usize,
    /// Vertices of the built mesh.
    pub vertices: usize,
    /// Triangles of the built mesh.
    pub faces: usize,
    /// Undirected edges.
    pub edges: usize,
    /// Edges with one face.
    pub boundary_edges: usize,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Whether every edge has two faces.
    pub closed: bool,
    /// `V − E + F` of the whole mesh.
    pub euler_characteristic: i64,
    /// The components.
    pub components: Vec<ComponentInfo>,
    /// Vertices per valence.
    pub valence_histogram: BTreeMap<usize, usize>,
    /// `[min, max]` corners of the bounding box.
    pub bounding_box: Option<[[f64; 3]; 2]>,
    /// Repairs made while building, by name (only those that happened).
    pub repairs: BTreeMap<String, usize>,
}

impl MeshInfo {
    /// Collects the figures of a loaded mesh.
    pub fn of(loaded: &LoadedMesh) -> Self {
        let m = &loaded.mesh;
        let mut valence_histogram = BTreeMap::new();
        for v in m.vertices() {
            *valence_histogram.entry(m.valence(v)).or_insert(0) += 1;
        }
        let components = m
            .components()
            .iter()
            .map(|c| ComponentInfo {
                faces: c.faces.len(),
                vertices: c.vertices,
                edges: c.edges,
                boundary_loops: c.boundary_loops,
                euler_characteristic: c.euler_characteristic(),
                genus: c.genus(),
            })
            .collect();
        Self {
            path: loaded.path.display().to_string(),
            file_faces: loaded.file_faces,
            polygons_triangulated: loaded.polygons_triangulated,
            polygons_fanned: loaded.polygons_fanned,
            vertices: m.num_vertices(),
            faces: m.num_faces(),
            edges: m.num_edges(),
            boundary_edges: m.edges().filter(|&e| m.is_boundary_edge(e)).count(),
            boundary_loops: m.boundary_loops().len(),
            closed: m.is_closed(),
            euler_characteristic: m.euler_characteristic(),
            components,
            valence_histogram,
            bounding_box: m
                .bounding_box()
                .map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
            repairs: loaded
                .report
                .repairs()
                .iter()
                .filter(|(_, n)| *n > 0)
                .map(|(k, n)| (k.to_string(), *n))
                .collect(),
        }
    }

    /// The human-readable report.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.path);
        let _ = writeln!(
            s,
            "  file faces      {}{}",
            self.file_faces,
            if self.polygons_triangulated + self.polygons_fanned > 0 {
                format!(
                    " ({} polygons triangulated, {} fanned)",
                    self.polygons_triangulated, self.polygons_fanned
                )
            } else {
                String::new()
            }
        );
        let _ = writeln!(s, "  vertices        {}", self.vertices);
        let _ = writeln!(s, "  faces           {}", self.faces);
        let _ = writeln!(
            s,
            "  edges           {} ({} on the boundary)",
            self.edges, self.boundary_edges
        );
        let _ = writeln!(s, "  boundary loops  {}", self.boundary_loops);
        let _ = writeln!(
            s,
            "  closed          {}",
            if self.closed { "yes" } else { "no" }
        );
        let _ = writeln!(s, "  euler (V-E+F)   {}", self.euler_characteristic);
        let _ = writeln!(s, "  components      {}", self.components.len());
        for (i, c) in self.components.iter().enumerate() {
            let _ = writeln!(
                s,
                "    #{i}: {} faces, {} vertices, {} boundary loops, euler {}, genus {}",
                c.faces, c.vertices, c.boundary_loops, c.euler_characteristic, c.genus
            );
        }
        let hist: Vec<String> = self
            .valence_histogram
            .iter()
            .map(|(v, n)| format!("{v}:{n}"))
            .collect();
        let _ = writeln!(s, "  valences        {}", hist.join(" "));
        if let Some([lo, hi]) = self.bounding_box {
            let _ = writeln!(
                s,
                "  bounding box    ({:.6}, {:.6}, {:.6}) .. ({:.6}, {:.6}, {:.6})",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            );
        }
        if self.repairs.is_empty() {
            let _ = writeln!(s, "  repairs         none");
        } else {
            let _ = writeln!(s, "  repairs");
            for (k, n) in &self.repairs {
                let _ = writeln!(s, "    {k}: {n}");
            }
        }
        s
    }
}

/// Runs `subtrace info`.
///
/// # Errors
///
/// A bad-input error if the mesh cannot be read or built.
pub fn run(args: &InfoArgs) -> Result<(), CliError> {
    let options = BuildOptions {
        weld: !args.no_weld,
        ..BuildOptions::default()
    };
    let loaded = load_mesh(&args.mesh, &options)?;
    let info = MeshInfo::of(&loaded);
    if args.json {
        let text = serde_json::to_string_pretty(&info).map_err(CliError::failure)?;
        println!("{text}");
    } else {
        print!("{}", info.to_text());
    }
    Ok(())
}
