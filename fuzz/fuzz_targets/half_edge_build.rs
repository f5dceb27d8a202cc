//! The half-edge build from arbitrary positions and index lists: an error or a mesh that
//! validates.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 2 {
        return;
    }
    let n = usize::from(data[0] % 32) + 1;
    let positions: Vec<[f64; 3]> = (0..n).map(|i| {
        let b = |k: usize| f64::from(*data.get(1 + (3 * i + k) % (data.len() - 1)).unwrap_or(&0));
        [b(0) / 7.0, b(1) / 5.0, b(2) / 3.0]
    }).collect();
    let tris: Vec<[u32; 3]> = data[1..].chunks_exact(3).map(|c| [u32::from(c[0] % 40), u32::from(c[1] % 40), u32::from(c[2] % 40)]).collect();
    if let Ok((mesh, _)) = subtrace_mesh::HalfEdgeMesh::build(&positions, &tris, &Default::default()) {
        mesh.validate().expect("a built mesh validates");
    }
});
