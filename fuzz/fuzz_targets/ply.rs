//! The PLY reader and the half-edge build on arbitrary bytes: errors, never panics; a
//! built mesh validates.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(soup) = subtrace_mesh::io::parse_ply(data, std::path::Path::new("fuzz.ply"))
        && let Ok((mesh, _)) = soup.build(&Default::default())
    {
        mesh.validate().expect("a built mesh validates");
    }
});
