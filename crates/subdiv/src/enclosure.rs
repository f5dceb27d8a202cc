//! What refinement can still make of a mesh: the tessellation of its current leaves and
//! each leaf's bounding volume. Whatever later passes make of a leaf, its tessellated
//! triangles lie in its volume (their corners and hanging vertices are limit points of its
//! patch, and the volume is convex), so every later tessellation lies in the union of the
//! volumes, and turns into this one by moving each point within them (`docs/algorithm.md`,
//! "Visibility": what visibility culling rests on).

use rayon::prelude::*;

use crate::bounds::BoundingVolume;
use crate::fan::Patch;
use crate::hierarchy::Hierarchy;
use crate::predicate::leaf_volume_with;
use crate::tessellation::Tessellation;

/// The current leaves of a hierarchy and the volumes that hold whatever they become.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Enclosure {
    /// The tessellation of the leaves now ([`Tessellation::of`]).
    pub tessellation: Tessellation,
    /// Per triangle of the tessellation, the index in `volumes` of its leaf's volume.
    pub volume_of: Vec<u32>,
    /// One bounding volume per leaf, in leaf order.
    pub volumes: Vec<BoundingVolume>,
}

impl Enclosure {
    /// The enclosure of `h`'s leaves.
    pub fn of(h: &Hierarchy) -> Self {
        let (tessellation, leaf_of) = Tessellation::with_leaves(h);
        // The leaves come in order, each with its triangles in a run.
        let mut leaves: Vec<u32> = Vec::new();
        let volume_of = leaf_of
            .iter()
            .map(|&t| {
                if leaves.last() != Some(&t) {
                    leaves.push(t);
                }
                (leaves.len() - 1) as u32
            })
            .collect();
        let volumes = leaves
            .par_iter()
            .map_init(Patch::default, |patch, &t| leaf_volume_with(h, t, patch))
            .collect();
        Self {
            tessellation,
            volume_of,
            volumes,
        }
    }
}
