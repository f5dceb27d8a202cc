//! Triangulating an n-gon face: constrained Delaunay triangulation (spade) of the polygon
//! projected onto its Newell plane, so concave faces come out right where a fan would not.

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// How a polygon was triangulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Triangulated {
    /// By constrained Delaunay triangulation in the Newell plane.
    Delaunay,
    /// By a fan from the first corner, because the polygon is degenerate (zero Newell
    /// normal, coincident corners in projection) or self-intersecting.
    Fan,
}

/// The Newell normal of a polygon (unnormalised; zero for a degenerate polygon).
pub fn newell_normal(points: &[DVec3]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for (i, p) in points.iter().enumerate() {
        let q = points[(i + 1) % points.len()];
        n += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

/// Triangulates the polygon with corners `points` (in winding order), pushing triangles of
/// indices into `points` onto `out`, wound like the polygon. Returns how it was done.
pub fn triangulate(points: &[DVec3], out: &mut Vec<[u32; 3]>) -> Triangulated {
    let n = points.len();
    debug_assert!(n >= 3);
    if n == 3 {
        out.push([0, 1, 2]);
        return Triangulated::Delaunay;
    }
    let start = out.len();
    if delaunay(points, out) {
        Triangulated::Delaunay
    } else {
        out.truncate(start);
        out.extend((1..n as u32 - 1).map(|i| [0, i, i + 1]));
        Triangulated::Fan
    }
}

fn delaunay(points: &[DVec3], out: &mut Vec<[u32; 3]>) -> bool {
    let normal = newell_normal(points);
    let Some(w) = normal.try_normalize() else {
        return false;
    };
    // (u, v, w) right-handed, so the polygon is counter-clockwise in (u, v).
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    let flat: Vec<DVec2> = points
        .iter()
        .map(|p| DVec2::new(p.dot(u), p.dot(v)))
        .collect();
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(flat.len());
    for p in &flat {
        match cdt.insert(Point2::new(p.x, p.y)) {
            Ok(h) => handles.push(h),
            Err(_) => return false,
        }
    }
    if cdt.num_vertices() != flat.len() {
        return false; // two corners coincide in projection
    }
    for i in 0..handles.len() {
        let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
        if !cdt.can_add_constraint(a, b) {
            return false; // self-intersecting
        }
        cdt.add_constraint(a, b);
    }
    // A constraint may have been split by a collinear corner; that is fine. Keep the faces
    // whose centroid lies inside the polygon (even-odd rule).
    let index_of = |h: spade::handles::FixedVertexHandle| {
        handles.iter().position(|&k| k == h).map(|i| i as u32)
    };
    let mut count = 0;
    for face in cdt.inner_faces() {
        let vs = face.vertices();
        let c = vs.iter().fold(DVec2::ZERO, |acc, v| {
            let p = v.position();
            acc + DVec2::new(p.x, p.y)
        }) / 3.0;
        if !inside(&flat, c) {
            continue;
        }
        let tri = [
            index_of(vs[0].fix()),
            index_of(vs[1].fix()),
            index_of(vs[2].fix()),
        ];
        match tri {
            [Some(a), Some(b), Some(c)] => out.push([a, b, c]),
            _ => return false,
        }
        count += 1;
    }
    count == points.len() - 2
}

fn inside(poly: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area2(p: &[DVec3], t: [u32; 3], n: DVec3) -> f64 {
        let [a, b, c] = t.map(|i| p[i as usize]);
        (b - a).cross(c - a).dot(n)
    }

    #[test]
    fn concave_polygon_is_triangulated_inside_with_its_winding() {
        // An L-shape (concave at corner 3), tilted out of the xy-plane.
        let flat = [
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        let p: Vec<DVec3> = flat
            .iter()
            .map(|&[x, y]| DVec3::new(x, y, 0.3 * x))
            .collect();
        let mut out = Vec::new();
        assert_eq!(triangulate(&p, &mut out), Triangulated::Delaunay);
        assert_eq!(out.len(), 4);
        let n = newell_normal(&p);
        let total: f64 = out.iter().map(|&t| area2(&p, t, n.normalize())).sum();
        assert!(
            out.iter().all(|&t| area2(&p, t, n) > 0.0),
            "all wound like the polygon"
        );
        // Twice the projected area of the L (3) scaled by the tilt.
        assert!(
            (total - 2.0 * 3.0 * (1.0f64 + 0.09).sqrt()).abs() < 1e-9,
            "{total}"
        );
        // A fan from corner 0 would have made triangle (0, 3, 4) partly outside; CDT does not
        // use the reflex diagonal 2-4.
        assert!(!out.iter().any(|t| t.contains(&2) && t.contains(&4)));
    }

    #[test]
    fn degenerate_polygon_falls_back_to_a_fan() {
        let p: Vec<DVec3> = (0..5).map(|i| DVec3::new(f64::from(i), 0.0, 0.0)).collect();
        let mut out = Vec::new();
        assert_eq!(triangulate(&p, &mut out), Triangulated::Fan);
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    }

    #[test]
    fn clockwise_polygon_keeps_its_winding() {
        let p: Vec<DVec3> = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]
            .iter()
            .map(|&[x, y]| DVec3::new(x, y, 0.0))
            .collect();
        let mut out = Vec::new();
        triangulate(&p, &mut out);
        assert!(out.iter().all(|&t| area2(&p, t, DVec3::Z) < 0.0));
    }
}
