//! Writes the reference image of the render tests, `tests/data/blob.ref.png`. Run it only
//! when a change to the renderer is meant to change that image, and look at the result.
//! Usage: `cargo run -p subtrace-render --example render_reference [WIDTH HEIGHT DIR]`; with
//! arguments it writes every layer into DIR instead (for looking at the scene).

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [w, h, dir] = &args[..] {
        let (world, camera) =
            common::blob_scene(w.parse().expect("width"), h.parse().expect("height"));
        let film = subtrace_render::TracedWorld::new(world).render(&camera);
        for layer in subtrace_render::Layer::ALL {
            let path = std::path::Path::new(dir).join(format!("{}.png", layer.name()));
            film.write_png(&path, layer).expect("writes");
        }
        film.write_exr(&std::path::Path::new(dir).join("all.exr"))
            .expect("writes");
        return;
    }
    let (world, camera) = common::blob_scene(96, 72);
    let film = subtrace_render::TracedWorld::new(world).render(&camera);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/blob.ref.png");
    film.write_png(&path, subtrace_render::Layer::Beauty)
        .expect("writes");
    println!("wrote {}", path.display());
}
