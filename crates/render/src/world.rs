//! What is rendered: triangle meshes with per-vertex normals and a material each, lights,
//! and the environment. A subtrace [`Tessellation`] becomes a [`RenderMesh`] directly; a
//! plain triangle mesh does too, without subdivision.

use glam::{DVec3, Vec3};
use subtrace_subdiv::Tessellation;

/// A linear-light RGB colour.
pub type Rgb = [f32; 3];

/// A surface material: diffuse, a Blinn-Phong specular lobe, and optional mirror reflection.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Diffuse albedo (linear RGB). Default: 0.7 grey.
    pub diffuse: Rgb,
    /// Specular colour. Default: 0.04 grey.
    pub specular: Rgb,
    /// Blinn-Phong exponent. Default: 64.
    pub shininess: f32,
    /// Fraction of mirror reflection. Default: 0.
    pub mirror: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            diffuse: [0.7; 3],
            specular: [0.04; 3],
            shininess: 64.0,
            mirror: 0.0,
        }
    }
}

/// A light.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Parallel light travelling along `direction`, with irradiance `intensity × color`.
    Directional {
        /// The direction the light travels (from the light to the scene).
        direction: DVec3,
        /// Colour.
        color: Rgb,
        /// Intensity.
        intensity: f32,
    },
    /// A point light with intensity falling off with the squared distance.
    Point {
        /// Position.
        position: DVec3,
        /// Colour.
        color: Rgb,
        /// Intensity.
        intensity: f32,
    },
}

/// A triangle mesh ready to render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderMesh {
    /// Positions.
    pub positions: Vec<Vec3>,
    /// Unit normals, one per vertex (empty: flat shading), then any that
    /// `normal_indices` names beyond them.
    pub normals: Vec<Vec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the indices into `normals` of its corners' normals (empty: the
    /// vertices' own). Crease vertices have one normal per side
    /// ([`Tessellation::normal_indices`]).
    pub normal_indices: Vec<[u32; 3]>,
    /// Subdivision level per triangle (empty: level 0).
    pub levels: Vec<u8>,
    /// Base triangle per triangle (empty: the triangle's own index).
    pub base: Vec<u32>,
    /// Index into the world's materials.
    pub material: usize,
}

impl RenderMesh {
    /// The mesh of a tessellation.
    pub fn from_tessellation(t: &Tessellation, material: usize) -> Self {
        Self {
            positions: t.positions.iter().map(|p| p.as_vec3()).collect(),
            normals: t.normals.iter().map(|n| n.as_vec3()).collect(),
            triangles: t.triangles.clone(),
            normal_indices: t.normal_indices.clone(),
            levels: t.levels.clone(),
            base: t.base.clone(),
            material,
        }
    }

    /// [`RenderMesh::from_tessellation`], the tessellation given up for it: its triangle,
    /// normal-index, level and base lists are taken as they are, not copied (the bunny at
    /// 1080p: 220 MB of its 12.95 M triangles' lists that a copy takes fresh from the
    /// system).
    pub fn from_owned_tessellation(t: Tessellation, material: usize) -> Self {
        Self {
            positions: t.positions.iter().map(|p| p.as_vec3()).collect(),
            normals: t.normals.iter().map(|n| n.as_vec3()).collect(),
            triangles: t.triangles,
            normal_indices: t.normal_indices,
            levels: t.levels,
            base: t.base,
            material,
        }
    }

    /// A plain triangle mesh with flat shading.
    pub fn plain(positions: &[DVec3], triangles: &[[u32; 3]], material: usize) -> Self {
        Self {
            positions: positions.iter().map(|p| p.as_vec3()).collect(),
            triangles: triangles.to_vec(),
            material,
            ..Self::default()
        }
    }
}

/// Everything a frame shows.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// The meshes.
    pub meshes: Vec<RenderMesh>,
    /// Their materials.
    pub materials: Vec<Material>,
    /// The lights.
    pub lights: Vec<Light>,
    /// Ambient light (linear RGB), added to every surface's diffuse colour. Default: 0.05 grey.
    pub ambient: Rgb,
    /// The background colour (linear RGB). Default: `[0.1, 0.11, 0.13]`, a dark blue-grey.
    pub background: Rgb,
    /// How many mirror bounces at most. Default 2.
    pub max_depth: u32,
}

impl Default for World {
    fn default() -> Self {
        Self {
            meshes: Vec::new(),
            materials: vec![Material::default()],
            lights: Vec::new(),
            ambient: [0.05; 3],
            background: [0.1, 0.11, 0.13],
            max_depth: 2,
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    #[test]
    fn a_tessellation_given_up_makes_the_mesh_a_borrowed_one_makes() {
        let t = Tessellation {
            positions: vec![
                DVec3::new(0.1, 0.2, 0.3),
                DVec3::new(1.0, 0.0, 0.5),
                DVec3::new(0.0, 1.0, -0.5),
                DVec3::new(1.0, 1.0, 0.25),
            ],
            normals: vec![DVec3::Z, DVec3::Z, DVec3::Y, DVec3::X, DVec3::NEG_Z],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            normal_indices: vec![[0, 1, 2], [4, 3, 2]],
            levels: vec![2, 3],
            base: vec![0, 7],
        };
        let borrowed = RenderMesh::from_tessellation(&t, 3);
        assert_eq!(borrowed.positions[1], Vec3::new(1.0, 0.0, 0.5));
        assert_eq!(borrowed.triangles, t.triangles);
        assert_eq!(RenderMesh::from_owned_tessellation(t, 3), borrowed);
    }
}
