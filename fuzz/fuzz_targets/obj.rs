//! The OBJ reader and the half-edge build on arbitrary bytes: errors, never panics; a
//! built mesh validates.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(soup) = subtrace_mesh::io::parse_obj(data, std::path::Path::new("fuzz.obj"))
        && let Ok((mesh, _)) = soup.build(&Default::default())
    {
        mesh.validate().expect("a built mesh validates");
    }
});
