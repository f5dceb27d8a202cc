//! Wavefront OBJ: reading `v` and `f` (every index form, negative indices, n-gons; groups and
//! objects merged into one mesh) with errors that name the line, and writing with
//! shortest round-trip number formatting.
//!
//! tobj is not used: it fans n-gons (wrong on concave faces), splits `o`/`g` groups into
//! separate vertex lists and reports no line numbers.

use std::io::Write;
use std::path::Path;

use glam::DVec3;

use super::polygon::{Triangulated, triangulate};
use super::{ReadError, ReadErrorKind};
use crate::soup::TriangleSoup;

/// Statements that are valid OBJ but carry nothing a triangle mesh needs.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "g",
    "o",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "mg",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
];

/// Parses OBJ text. `path` is only used in errors.
pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<TriangleSoup, ReadError> {
    let err = |line: usize, kind: ReadErrorKind| ReadError::at_line(path, line, kind);
    let mut positions: Vec<[f64; 3]> = Vec::new();
    // Polygons as (first index in `refs`, corner count, line).
    let mut polys: Vec<(u32, u32, u32)> = Vec::new();
    let mut refs: Vec<u32> = Vec::new();
    // Positive references are checked at the end (forward references are allowed).
    let mut max_ref: Option<(u32, usize)> = None;

    for (line_no, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = line_no + 1;
        if raw.contains(&0) {
            return Err(err(line_no, ReadErrorKind::NotText("a NUL byte".into())));
        }
        let text = std::str::from_utf8(raw).map_err(|_| {
            err(
                line_no,
                ReadErrorKind::NotText("bytes that are not UTF-8".into()),
            )
        })?;
        let text = text.split('#').next().unwrap_or("").trim();
        let mut tokens = text.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let mut p = [0.0f64; 3];
                for (k, slot) in p.iter_mut().enumerate() {
                    let tok = tokens.next().ok_or_else(|| {
                        err(
                            line_no,
                            ReadErrorKind::Expected(format!("3 coordinates after 'v', found {k}")),
                        )
                    })?;
                    *slot = parse_number(tok).ok_or_else(|| {
                        err(
                            line_no,
                            ReadErrorKind::Expected(format!("a number, found '{tok}'")),
                        )
                    })?;
                    if !slot.is_finite() {
                        return Err(err(line_no, ReadErrorKind::NonFinite(tok.to_string())));
                    }
                }
                // Optional w or r g b: must be numbers, otherwise ignored.
                for tok in tokens {
                    parse_number(tok).ok_or_else(|| {
                        err(
                            line_no,
                            ReadErrorKind::Expected(format!("a number, found '{tok}'")),
                        )
                    })?;
                }
                positions.push(p);
            }
            "f" => {
                let first = refs.len() as u32;
                for tok in tokens {
                    let index_text = tok.split('/').next().unwrap_or("");
                    let index: i64 = index_text.parse().map_err(|_| {
                        err(
                            line_no,
                            ReadErrorKind::Expected(format!("a vertex index, found '{tok}'")),
                        )
                    })?;
                    let resolved = match index {
                        0 => return Err(err(line_no, ReadErrorKind::ZeroIndex)),
                        i if i > 0 => {
                            let i = u32::try_from(i - 1).map_err(|_| {
                                err(
                                    line_no,
                                    ReadErrorKind::IndexOutOfRange {
                                        index,
                                        count: positions.len(),
                                    },
                                )
                            })?;
                            if max_ref.is_none_or(|(m, _)| i > m) {
                                max_ref = Some((i, line_no));
                            }
                            i
                        }
                        i => {
                            let r = positions.len() as i64 + i;
                            if r < 0 {
                                return Err(err(
                                    line_no,
                                    ReadErrorKind::IndexOutOfRange {
                                        index,
                                        count: positions.len(),
                                    },
                                ));
                            }
                            r as u32
                        }
                    };
                    refs.push(resolved);
                }
                let count = refs.len() as u32 - first;
                if count < 3 {
                    return Err(err(
                        line_no,
                        ReadErrorKind::Expected(format!(
                            "at least 3 vertices in a face, found {count}"
                        )),
                    ));
                }
                polys.push((first, count, line_no as u32));
            }
            k if IGNORED.contains(&k) => {}
            _ => {} // Unknown statements are ignored, as OBJ readers conventionally do.
        }
    }
    if let Some((m, line)) = max_ref
        && m as usize >= positions.len()
    {
        return Err(err(
            line,
            ReadErrorKind::IndexOutOfRange {
                index: i64::from(m) + 1,
                count: positions.len(),
            },
        ));
    }
    if polys.is_empty() {
        return Err(ReadError::whole_file(path, ReadErrorKind::NoFaces));
    }
    let mut soup = TriangleSoup {
        file_faces: polys.len(),
        ..TriangleSoup::default()
    };
    let mut corner_points: Vec<DVec3> = Vec::new();
    let mut local: Vec<[u32; 3]> = Vec::new();
    for (face, &(first, count, _line)) in polys.iter().enumerate() {
        let corners = &refs[first as usize..(first + count) as usize];
        if count == 3 {
            soup.triangles.push([corners[0], corners[1], corners[2]]);
            soup.source_faces.push(face as u32);
            continue;
        }
        corner_points.clear();
        corner_points.extend(
            corners
                .iter()
                .map(|&i| DVec3::from_array(positions[i as usize])),
        );
        local.clear();
        match triangulate(&corner_points, &mut local) {
            Triangulated::Delaunay => soup.polygons_triangulated += 1,
            Triangulated::Fan => soup.polygons_fanned += 1,
        }
        for t in &local {
            soup.triangles.push(t.map(|i| corners[i as usize]));
            soup.source_faces.push(face as u32);
        }
    }
    soup.positions = positions;
    Ok(soup)
}

/// Parses a decimal number as OBJ writes them (also `nan`/`inf`, which the caller rejects).
fn parse_number(tok: &str) -> Option<f64> {
    tok.parse::<f64>().ok()
}

/// Writes `positions` and `triangles` as OBJ. Numbers use Rust's shortest round-trip
/// formatting, so the file reads back bit-identical.
pub fn write_obj<W: Write>(
    out: &mut W,
    positions: &[DVec3],
    triangles: impl Iterator<Item = [u32; 3]>,
    comment: &str,
) -> std::io::Result<()> {
    for line in comment.lines() {
        writeln!(out, "# {line}")?;
    }
    for p in positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for [a, b, c] in triangles {
        writeln!(out, "f {} {} {}", a + 1, b + 1, c + 1)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<TriangleSoup, ReadError> {
        parse_obj(s.as_bytes(), Path::new("t.obj"))
    }

    #[test]
    fn every_index_form_and_negative_indices() {
        let s = parse(
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
             f 1 2 3\nf 1/1 3/1 4/1\ng part\nf 1/1/1 2/1/1 4/1/1\no obj\nf 2//1 3//1 4//1\nf -4 -3 -2\n",
        )
        .unwrap();
        assert_eq!(
            s.triangles,
            vec![[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3], [0, 1, 2]]
        );
        assert_eq!(s.positions.len(), 4);
    }

    #[test]
    fn quads_are_triangulated_and_counted() {
        let s = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(s.triangles.len(), 2);
        assert_eq!(
            (
                s.file_faces,
                s.polygons_triangulated,
                s.source_faces.clone()
            ),
            (1, 1, vec![0, 0])
        );
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("v 0 0 0\nv 1 x 0\n").unwrap_err();
        assert_eq!(
            (e.line, e.to_string().contains("t.obj:2:")),
            (Some(2), true),
            "{e}"
        );
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 0\n").unwrap_err();
        assert!(
            matches!(e.kind, ReadErrorKind::ZeroIndex) && e.line == Some(5),
            "{e}"
        );
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").unwrap_err();
        assert!(
            matches!(
                e.kind,
                ReadErrorKind::IndexOutOfRange { index: 4, count: 3 }
            ) && e.line == Some(4)
        );
        let e = parse("v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap_err();
        assert_eq!(e.line, Some(3));
        let e = parse("v 0 0 nan\n").unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::NonFinite(_)));
        let e = parse("").unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::NoFaces) && e.line.is_none());
        let e = parse_obj(b"v 0 0 0\n\xff\xfe\x00garbage", Path::new("g.obj")).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::NotText(_)) && e.line == Some(2));
        let e = parse("v 0 0 0\nf -2 1 1\n").unwrap_err();
        assert!(matches!(
            e.kind,
            ReadErrorKind::IndexOutOfRange { index: -2, .. }
        ));
    }

    #[test]
    fn written_numbers_read_back_bit_identical() {
        let p = vec![
            DVec3::new(0.1, 1.0 / 3.0, -2.5e-300),
            DVec3::new(1e300, -0.0, 7.0),
            DVec3::new(f64::MIN_POSITIVE, 1.0, 2.0),
        ];
        let mut buf = Vec::new();
        write_obj(&mut buf, &p, [[0u32, 1, 2]].into_iter(), "test").unwrap();
        let s = parse_obj(&buf, Path::new("w.obj")).unwrap();
        for (a, b) in s.positions.iter().zip(&p) {
            assert_eq!(a.map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
    }
}
