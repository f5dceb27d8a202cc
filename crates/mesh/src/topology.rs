//! Global topology: boundary loops, connected components, Euler characteristic and genus.

use crate::half_edge::HalfEdgeMesh;
use crate::ids::{FaceId, HalfEdgeId};

/// One connected component of a mesh, with its counts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Component {
    /// Its faces.
    pub faces: Vec<FaceId>,
    /// Vertices used by its faces.
    pub vertices: usize,
    /// Its undirected edges.
    pub edges: usize,
    /// Its boundary loops.
    pub boundary_loops: usize,
}

impl Component {
    /// `V − E + F`.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces.len() as i64
    }

    /// The genus of the (orientable) surface: `g = (2 − χ − b) / 2`.
    pub fn genus(&self) -> i64 {
        (2 - self.euler_characteristic() - self.boundary_loops as i64) / 2
    }

    /// Whether it has no boundary.
    pub fn is_closed(&self) -> bool {
        self.boundary_loops == 0
    }
}

impl HalfEdgeMesh {
    /// The boundary loops, each as its boundary half-edges in order (each half-edge's
    /// destination is the next one's origin; the face is on the left).
    pub fn boundary_loops(&self) -> Vec<Vec<HalfEdgeId>> {
        let mut seen = vec![false; self.num_half_edges()];
        let mut loops = Vec::new();
        for h0 in (0..self.num_half_edges()).map(HalfEdgeId::new) {
            if seen[h0.idx()] || !self.is_boundary_half_edge(h0) {
                continue;
            }
            let mut lp = Vec::new();
            let mut h = h0;
            loop {
                seen[h.idx()] = true;
                lp.push(h);
                // The next boundary half-edge starts at dest(h): its stored outgoing one.
                h = self
                    .outgoing(self.dest(h))
                    .expect("a boundary vertex has an outgoing half-edge");
                if h == h0 || seen[h.idx()] {
                    break;
                }
            }
            loops.push(lp);
        }
        loops
    }

    /// The connected components (through shared edges), in order of their first face.
    pub fn components(&self) -> Vec<Component> {
        let nf = self.num_faces();
        let mut label = vec![u32::MAX; nf];
        let mut comps: Vec<Component> = Vec::new();
        let mut stack = Vec::new();
        for root in 0..nf {
            if label[root] != u32::MAX {
                continue;
            }
            let c = comps.len() as u32;
            label[root] = c;
            stack.push(root);
            let mut faces = Vec::new();
            while let Some(f) = stack.pop() {
                faces.push(FaceId::new(f));
                for h in self.face_half_edges(FaceId::new(f)) {
                    if let Some(t) = self.twin(h) {
                        let g = self.face(t).idx();
                        if label[g] == u32::MAX {
                            label[g] = c;
                            stack.push(g);
                        }
                    }
                }
            }
            faces.sort_unstable();
            comps.push(Component {
                faces,
                vertices: 0,
                edges: 0,
                boundary_loops: 0,
            });
        }
        let comp_of_vertex =
            |v: crate::VertexId| self.outgoing(v).map(|h| label[self.face(h).idx()] as usize);
        for v in self.vertices() {
            if let Some(c) = comp_of_vertex(v) {
                comps[c].vertices += 1;
            }
        }
        for e in self.edges() {
            comps[label[self.face(self.edge_half_edge(e)).idx()] as usize].edges += 1;
        }
        for lp in self.boundary_loops() {
            comps[label[self.face(lp[0]).idx()] as usize].boundary_loops += 1;
        }
        comps
    }

    /// Whether every edge has two faces.
    pub fn is_closed(&self) -> bool {
        (0..self.num_half_edges()).all(|h| !self.is_boundary_half_edge(HalfEdgeId::new(h)))
    }

    /// `V − E + F` of the whole mesh (isolated vertices count).
    pub fn euler_characteristic(&self) -> i64 {
        self.num_vertices() as i64 - self.num_edges() as i64 + self.num_faces() as i64
    }
}

#[cfg(test)]
mod tests {
    use crate::{BuildOptions, HalfEdgeMesh};
    use subtrace_fixtures as fx;

    fn build(s: &fx::Soup) -> HalfEdgeMesh {
        HalfEdgeMesh::build(&s.positions, &s.triangles, &BuildOptions::default())
            .unwrap()
            .0
    }

    #[test]
    fn genus_and_loops_of_simple_shapes() {
        let t = build(&fx::torus(10, 6));
        let c = t.components();
        assert_eq!(c.len(), 1);
        assert_eq!(
            (
                c[0].euler_characteristic(),
                c[0].genus(),
                c[0].boundary_loops
            ),
            (0, 1, 0)
        );
        let g = build(&fx::grid(4, 4));
        let loops = g.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 16);
        for w in loops[0].windows(2) {
            assert_eq!(g.dest(w[0]), g.origin(w[1]));
        }
        assert_eq!(g.components()[0].genus(), 0);
        assert!(!g.is_closed() && t.is_closed());
    }

    #[test]
    fn two_shapes_are_two_components() {
        let a = fx::icosahedron();
        let b = fx::torus(6, 4);
        let off = a.positions.len() as u32;
        let mut p = a.positions.clone();
        p.extend(b.positions.iter().map(|q| [q[0] + 10.0, q[1], q[2]]));
        let mut t = a.triangles.clone();
        t.extend(b.triangles.iter().map(|f| f.map(|i| i + off)));
        let m = HalfEdgeMesh::build(&p, &t, &BuildOptions::default())
            .unwrap()
            .0;
        let c = m.components();
        assert_eq!(c.iter().map(|c| c.genus()).collect::<Vec<_>>(), vec![0, 1]);
        assert_eq!(m.euler_characteristic(), 2);
    }
}
