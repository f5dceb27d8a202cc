//! Stanford PLY through ply-rs-bw (the maintained fork of ply-rs): reading ascii and binary
//! (either endianness), float or double coordinates, any integer list type for faces;
//! writing binary little endian with optional per-face integer properties.

use std::io::Write;
use std::path::Path;

use glam::DVec3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    Addable, BeginList, ElementDef, Encoding, Header, Property, PropertyAccess,
    PropertyAccessResult, PropertyDef, PropertyType, ScalarType,
};
use ply_rs_bw::writer::Writer;

use super::polygon::{Triangulated, triangulate};
use super::{ReadError, ReadErrorKind};
use crate::soup::TriangleSoup;

/// A per-face integer property written to PLY (for example a subdivision `level`).
#[derive(Clone, Copy, Debug)]
pub struct FaceProperty<'a> {
    /// The property name in the header.
    pub name: &'a str,
    /// One value per face.
    pub values: &'a [i32],
}

#[derive(Default)]
struct PlyVertex {
    p: [f64; 3],
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        Self::default()
    }
    fn set_float(&mut self, name: &str, value: f32) -> PropertyAccessResult {
        self.set_double(name, f64::from(value))
    }
    fn set_double(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        match name {
            "x" => self.p[0] = value,
            "y" => self.p[1] = value,
            "z" => self.p[2] = value,
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }
    fn get_double(&self, name: &str) -> Option<f64> {
        match name {
            "x" => Some(self.p[0]),
            "y" => Some(self.p[1]),
            "z" => Some(self.p[2]),
            _ => None,
        }
    }
}

/// A face's corner indices, kept in whatever integer type the file uses.
#[derive(Default)]
struct PlyFace {
    ints: Vec<i32>,
    uints: Vec<u32>,
    wide: Vec<i64>,
}

impl PlyFace {
    fn is_index_list(name: &str) -> bool {
        name == "vertex_indices" || name == "vertex_index"
    }
    fn set_wide(&mut self, name: &str, v: impl IntoIterator<Item = i64>) -> PropertyAccessResult {
        if !Self::is_index_list(name) {
            return PropertyAccessResult::Ignored;
        }
        self.wide = v.into_iter().collect();
        PropertyAccessResult::Set
    }
    fn indices(&self) -> impl Iterator<Item = i64> + '_ {
        self.ints
            .iter()
            .map(|&i| i64::from(i))
            .chain(self.uints.iter().map(|&i| i64::from(i)))
            .chain(self.wide.iter().copied())
    }
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        Self::default()
    }
    fn begin_list_int(&mut self, name: &str, _len: usize) -> BeginList<'_, i32> {
        if Self::is_index_list(name) {
            BeginList::Fill(&mut self.ints)
        } else {
            BeginList::UseSetter
        }
    }
    fn begin_list_uint(&mut self, name: &str, _len: usize) -> BeginList<'_, u32> {
        if Self::is_index_list(name) {
            BeginList::Fill(&mut self.uints)
        } else {
            BeginList::UseSetter
        }
    }
    fn set_list_int(&mut self, _name: &str, _v: Vec<i32>) -> PropertyAccessResult {
        PropertyAccessResult::Ignored
    }
    fn set_list_uint(&mut self, _name: &str, _v: Vec<u32>) -> PropertyAccessResult {
        PropertyAccessResult::Ignored
    }
    fn set_list_char(&mut self, name: &str, v: Vec<i8>) -> PropertyAccessResult {
        self.set_wide(name, v.into_iter().map(i64::from))
    }
    fn set_list_uchar(&mut self, name: &str, v: Vec<u8>) -> PropertyAccessResult {
        self.set_wide(name, v.into_iter().map(i64::from))
    }
    fn set_list_short(&mut self, name: &str, v: Vec<i16>) -> PropertyAccessResult {
        self.set_wide(name, v.into_iter().map(i64::from))
    }
    fn set_list_ushort(&mut self, name: &str, v: Vec<u16>) -> PropertyAccessResult {
        self.set_wide(name, v.into_iter().map(i64::from))
    }
    fn set_property(&mut self, _name: &str, _property: Property) -> PropertyAccessResult {
        PropertyAccessResult::Ignored
    }
}

/// An element we do not need (edges, materials, ...): read and dropped.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

fn check_header(header: &Header, path: &Path) -> Result<(), ReadError> {
    let bad = |what: String| ReadError::whole_file(path, ReadErrorKind::Header(what));
    let vertex = header
        .elements
        .get("vertex")
        .ok_or_else(|| bad("no 'vertex' element".into()))?;
    for axis in ["x", "y", "z"] {
        match vertex.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(ScalarType::Float | ScalarType::Double)) => {}
            Some(t) => {
                return Err(bad(format!(
                    "vertex property '{axis}' is {}, expected float or double",
                    type_name(t)
                )));
            }
            None => return Err(bad(format!("vertex element has no '{axis}' property"))),
        }
    }
    let face = header
        .elements
        .get("face")
        .ok_or_else(|| bad("no 'face' element".into()))?;
    let list = face
        .properties
        .iter()
        .find(|(k, _)| PlyFace::is_index_list(k))
        .ok_or_else(|| {
            bad("face element has no 'vertex_indices' (or 'vertex_index') list".into())
        })?;
    match &list.1.data_type {
        PropertyType::List(_, ScalarType::Float | ScalarType::Double) => Err(bad(format!(
            "face property '{}' must be a list of integers",
            list.0
        ))),
        PropertyType::List(..) => Ok(()),
        PropertyType::Scalar(_) => Err(bad(format!("face property '{}' must be a list", list.0))),
    }
}

/// A property type as a PLY header spells it (`int`, `list uchar int`).
fn type_name(t: &PropertyType) -> String {
    let scalar = |s: &ScalarType| match s {
        ScalarType::Char => "char",
        ScalarType::UChar => "uchar",
        ScalarType::Short => "short",
        ScalarType::UShort => "ushort",
        ScalarType::Int => "int",
        ScalarType::UInt => "uint",
        ScalarType::Float => "float",
        ScalarType::Double => "double",
    };
    match t {
        PropertyType::Scalar(s) => scalar(s).to_string(),
        PropertyType::List(n, s) => format!("list {} {}", scalar(n), scalar(s)),
    }
}

/// Parses a PLY file's bytes. `path` is only used in errors.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<TriangleSoup, ReadError> {
    let mut reader = Reader::new(bytes);
    let vertex_parser = Parser::<PlyVertex>::new();
    let header = vertex_parser.read_header(&mut reader).map_err(|e| {
        let (main, quoted) = ply_message(&e);
        let what = match quoted {
            Some(q) if !main.contains(&q) => format!("{main}: '{q}'"),
            _ => main,
        };
        match e.line() {
            Some(line) => ReadError::at_line(path, line, ReadErrorKind::Header(what)),
            None => ReadError::whole_file(path, ReadErrorKind::Header(what)),
        }
    })?;
    check_header(&header, path)?;
    let ascii = header.encoding == Encoding::Ascii;
    let payload_error = |e: ply_rs_bw::parser::ParseError, element: &str| {
        let (main, quoted) = ply_message(&e);
        match (ascii, e.line(), quoted) {
            (true, Some(line), Some(q)) => ReadError::at_line(
                path,
                line,
                ReadErrorKind::Expected(format!(
                    "a line of element '{element}' as the header declares it, found '{q}'"
                )),
            ),
            (true, Some(line), None) => ReadError::at_line(
                path,
                line,
                ReadErrorKind::Expected(format!("element '{element}': {main}")),
            ),
            (true, None, _) => ReadError::whole_file(
                path,
                ReadErrorKind::Expected(format!("element '{element}': {main}")),
            ),
            (false, _, _) => ReadError::whole_file(path, ReadErrorKind::Binary(main)),
        }
    };
    let face_parser = Parser::<PlyFace>::new();
    let skip_parser = Parser::<Skip>::new();
    let mut vertices: Vec<PlyVertex> = Vec::new();
    let mut faces: Vec<PlyFace> = Vec::new();
    let mut face_first_line = 0usize;
    let mut vertex_first_line = 0usize;
    for (name, def) in &header.elements {
        let here = reader.line().max(1); // the next line to be read, 1-based
        match name.as_str() {
            "vertex" => {
                vertex_first_line = here;
                vertices = vertex_parser
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_error(e, name))?;
            }
            "face" => {
                face_first_line = here;
                faces = face_parser
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_error(e, name))?;
            }
            _ => {
                skip_parser
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_error(e, name))?;
            }
        }
    }
    let locate = |first_line: usize, i: usize, kind: ReadErrorKind| {
        if ascii {
            ReadError::at_line(path, first_line + i, kind)
        } else {
            ReadError::whole_file(path, kind)
        }
    };
    let mut soup = TriangleSoup {
        positions: Vec::with_capacity(vertices.len()),
        file_faces: faces.len(),
        ..TriangleSoup::default()
    };
    for (i, v) in vertices.iter().enumerate() {
        if let Some(c) = v.p.iter().find(|c| !c.is_finite()) {
            return Err(locate(
                vertex_first_line,
                i,
                ReadErrorKind::NonFinite(format!("{c} (vertex {i})")),
            ));
        }
        soup.positions.push(v.p);
    }
    let n = soup.positions.len();
    let mut corners: Vec<u32> = Vec::new();
    let mut points: Vec<DVec3> = Vec::new();
    let mut local: Vec<[u32; 3]> = Vec::new();
    soup.triangles.reserve(faces.len());
    soup.source_faces.reserve(faces.len());
    for (f, face) in faces.iter().enumerate() {
        corners.clear();
        for index in face.indices() {
            if index < 0 || index as u64 >= n as u64 {
                return Err(locate(
                    face_first_line,
                    f,
                    ReadErrorKind::IndexOutOfRange { index, count: n },
                ));
            }
            corners.push(index as u32);
        }
        match corners.len() {
            0..=2 => {
                return Err(locate(
                    face_first_line,
                    f,
                    ReadErrorKind::Expected(format!(
                        "at least 3 vertices in face {f}, found {}",
                        corners.len()
                    )),
                ));
            }
            3 => soup.triangles.push([corners[0], corners[1], corners[2]]),
            _ => {
                points.clear();
                points.extend(
                    corners
                        .iter()
                        .map(|&i| DVec3::from_array(soup.positions[i as usize])),
                );
                local.clear();
                match triangulate(&points, &mut local) {
                    Triangulated::Delaunay => soup.polygons_triangulated += 1,
                    Triangulated::Fan => soup.polygons_fanned += 1,
                }
                for t in &local {
                    soup.triangles.push(t.map(|i| corners[i as usize]));
                    soup.source_faces.push(f as u32);
                }
                continue;
            }
        }
        soup.source_faces.push(f as u32);
    }
    if soup.triangles.is_empty() {
        return Err(ReadError::whole_file(path, ReadErrorKind::NoFaces));
    }
    Ok(soup)
}

/// ply-rs-bw's message without its "Line N: " prefix and nested detail: its first line, and
/// the offending text if it quotes one.
fn ply_message(e: &ply_rs_bw::parser::ParseError) -> (String, Option<String>) {
    let full = e.to_string();
    let mut main = full.lines().next().unwrap_or("").trim().to_string();
    if let Some(rest) = main.strip_prefix("Line ")
        && let Some(j) = rest.find(": ")
        && rest[..j].chars().all(|c| c.is_ascii_digit())
    {
        main = rest[j + 2..].to_string();
    }
    let main = main.trim_end_matches('.').to_string();
    let quoted = full.find("String: '").and_then(|i| {
        let rest = &full[i + 9..];
        rest.find('\'').map(|j| rest[..j].trim().to_string())
    });
    (main, quoted)
}

/// One element of the output, vertex or face, for ply-rs-bw's writer.
#[derive(Default)]
struct OutElement<'a> {
    p: [f64; 3],
    tri: [u32; 3],
    names: &'a [&'a str],
    values: Vec<i32>,
}

impl PropertyAccess for OutElement<'_> {
    fn new() -> Self {
        Self::default()
    }
    fn get_double(&self, name: &str) -> Option<f64> {
        match name {
            "x" => Some(self.p[0]),
            "y" => Some(self.p[1]),
            "z" => Some(self.p[2]),
            _ => None,
        }
    }
    fn get_list_uint(&self, name: &str) -> Option<&[u32]> {
        (name == "vertex_indices").then_some(&self.tri[..])
    }
    fn get_int(&self, name: &str) -> Option<i32> {
        self.names
            .iter()
            .position(|n| *n == name)
            .map(|i| self.values[i])
    }
}

/// Writes binary little-endian PLY: double `x y z`, `list uchar uint vertex_indices`, then
/// one `int` per face property.
///
/// # Panics
///
/// If a property has not one value per face.
pub fn write_ply<W: Write>(
    out: &mut W,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    face_properties: &[FaceProperty<'_>],
    comment: &str,
) -> std::io::Result<()> {
    for prop in face_properties {
        assert_eq!(
            prop.values.len(),
            triangles.len(),
            "one value per face for '{}'",
            prop.name
        );
    }
    let mut header = Header::new();
    header.encoding = Encoding::BinaryLittleEndian;
    for line in comment.lines() {
        header.comments.push(line.to_string());
    }
    let mut vertex = ElementDef::new("vertex".to_string());
    for axis in ["x", "y", "z"] {
        vertex.properties.add(PropertyDef::new(
            axis.to_string(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    vertex.count = positions.len();
    let mut face = ElementDef::new("face".to_string());
    face.properties.add(PropertyDef::new(
        "vertex_indices".to_string(),
        PropertyType::List(ScalarType::UChar, ScalarType::UInt),
    ));
    for prop in face_properties {
        face.properties.add(PropertyDef::new(
            prop.name.to_string(),
            PropertyType::Scalar(ScalarType::Int),
        ));
    }
    face.count = triangles.len();
    header.elements.add(vertex.clone());
    header.elements.add(face.clone());
    let writer = Writer::<OutElement<'_>>::new();
    writer.write_header(out, &header)?;
    let mut e = OutElement::default();
    for p in positions {
        e.p = p.to_array();
        writer.write_little_endian_element(out, &e, &vertex)?;
    }
    let names: Vec<&str> = face_properties.iter().map(|p| p.name).collect();
    let mut e = OutElement {
        names: &names,
        values: vec![0; names.len()],
        ..OutElement::default()
    };
    for (f, t) in triangles.iter().enumerate() {
        e.tri = *t;
        for (slot, prop) in e.values.iter_mut().zip(face_properties) {
            *slot = prop.values[f];
        }
        writer.write_little_endian_element(out, &e, &face)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &[u8]) -> Result<TriangleSoup, ReadError> {
        parse_ply(s, Path::new("t.ply"))
    }

    const ASCII: &str = "ply\nformat ascii 1.0\ncomment test\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n";

    #[test]
    fn ascii_with_a_quad() {
        let s = parse(ASCII.as_bytes()).unwrap();
        assert_eq!(s.positions.len(), 4);
        assert_eq!(s.triangles.len(), 3);
        assert_eq!(s.source_faces, vec![0, 1, 1]);
    }

    #[test]
    fn ascii_errors_name_the_line() {
        let bad = ASCII.replace("1 1 0\n", "1 q 0\n");
        let e = parse(bad.as_bytes()).unwrap_err();
        assert_eq!(e.line, Some(13), "{e}");
        let bad = ASCII.replace("3 0 1 2\n", "3 0 1 9\n");
        let e = parse(bad.as_bytes()).unwrap_err();
        assert_eq!(e.line, Some(15), "{e}");
        assert!(matches!(
            e.kind,
            ReadErrorKind::IndexOutOfRange { index: 9, count: 4 }
        ));
        let bad = ASCII.replace("format ascii 1.0", "format asci 1.0");
        let e = parse(bad.as_bytes()).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Header(_)), "{e}");
        assert_eq!(e.line, Some(2), "{e}");
        let bad = ASCII.replace("0 1 0\n3", "0 1 nan\n3");
        let e = parse(bad.as_bytes()).unwrap_err();
        assert_eq!(e.line, Some(14), "{e}");
        assert!(e.to_string().contains("nan"), "{e}");
    }

    #[test]
    fn binary_round_trip_with_properties_and_both_endiannesses() {
        let p = vec![
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.0 / 3.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, -7.5),
        ];
        let t = vec![[0u32, 1, 2]];
        let mut buf = Vec::new();
        write_ply(
            &mut buf,
            &p,
            &t,
            &[FaceProperty {
                name: "level",
                values: &[3],
            }],
            "c",
        )
        .unwrap();
        let s = parse(&buf).unwrap();
        assert_eq!(s.triangles, t);
        for (a, b) in s.positions.iter().zip(&p) {
            assert_eq!(*a, b.to_array());
        }
        // Big endian, float coordinates, ushort list: hand-made.
        let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar ushort vertex_indices\nend_header\n".to_vec();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in v {
                be.extend(c.to_be_bytes());
            }
        }
        be.push(3);
        for i in [0u16, 1, 2] {
            be.extend(i.to_be_bytes());
        }
        let s = parse(&be).unwrap();
        assert_eq!(s.triangles, vec![[0, 1, 2]]);
        assert_eq!(s.positions[1], [1.0, 0.0, 0.0]);
        // Truncated.
        let e = parse(&be[..be.len() - 3]).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::Binary(_)), "{e}");
    }
}
