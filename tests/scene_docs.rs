//! Every example in `docs/scene-format.md` parses as a valid scene (relative to
//! `data/scenes`, as the shipped scenes are).

use std::path::Path;

use subtrace::scene::Scene;

#[test]
fn every_example_in_the_scene_format_page_parses() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("docs/scene-format.md")).unwrap();
    let mut examples = Vec::new();
    let mut current: Option<String> = None;
    for line in page.lines() {
        match (&mut current, line.trim()) {
            (None, "```toml") => current = Some(String::new()),
            (Some(_), "```") => examples.push(current.take().unwrap()),
            (Some(buf), _) => {
                buf.push_str(line);
                buf.push('\n');
            }
            _ => {}
        }
    }
    assert!(examples.len() >= 6, "found {} examples", examples.len());
    let dir = root.join("data/scenes");
    for (i, text) in examples.iter().enumerate() {
        let path = dir.join(format!(".doc-example-{}-{i}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let result = Scene::load(&path, &[]);
        std::fs::remove_file(&path).ok();
        let scene = result.unwrap_or_else(|e| panic!("example {i}: {e:#}\n{text}"));
        for o in &scene.config.objects {
            assert!(
                scene.resolve(o.mesh.get_ref()).exists(),
                "example {i}: {}",
                o.mesh.get_ref().display()
            );
        }
    }
}
