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

/// The scene a defaults row is checked in: the least a scene needs, plus one light so the
/// `[[lights]]` keys have an entry to go into.
const BASE: &str = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n\n[[objects]]\nmesh = \"m.obj\"\n\n[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\n";

/// `BASE` with `key = value` written into `section`.
fn with_key(section: &str, key: &str, value: &str) -> String {
    let line = format!("{key} = {value}\n");
    match section {
        "[camera]" => BASE.replacen("[camera]\n", &format!("[camera]\n{line}"), 1),
        "[[objects]]" => BASE.replacen(
            "mesh = \"m.obj\"\n",
            &format!("mesh = \"m.obj\"\n{line}"),
            1,
        ),
        "[objects.material]" => BASE.replacen(
            "mesh = \"m.obj\"\n",
            &format!("mesh = \"m.obj\"\n[objects.material]\n{line}"),
            1,
        ),
        "[[lights]]" => format!("{BASE}{line}"),
        table => format!("{BASE}\n{table}\n{line}"),
    }
}

#[test]
fn every_default_in_the_scene_format_tables_is_the_codes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("docs/scene-format.md")).unwrap();
    let path = Path::new("s.toml");
    let base = Scene::from_text(path, BASE, &[]).unwrap().config;
    let mut section = String::new();
    let mut checked = 0;
    for line in page.lines() {
        // Sections: "## `[camera]`" headings and "`[objects.material]`:" lead-ins.
        let heading = line.trim_start_matches("## ").trim_end_matches(':');
        if heading.starts_with("`[") && heading.ends_with("]`") {
            section = heading.trim_matches('`').to_string();
            continue;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() != 5 || !cells[1].starts_with('`') || cells[1] == "key" {
            continue;
        }
        // "`width`, `height`" with "`640`, `480`": one default per key.
        let keys: Vec<&str> = cells[1]
            .split("`, `")
            .map(|k| k.trim_matches('`'))
            .collect();
        let defaults: Vec<&str> = cells[2]
            .split("`, `")
            .map(|d| d.trim_matches('`'))
            .collect();
        if keys.len() != defaults.len() || !cells[2].starts_with('`') {
            continue; // "required", "none", "the scene's": no value to compare
        }
        for (key, default) in keys.iter().zip(&defaults) {
            let text = with_key(&section, key, default);
            let written = Scene::from_text(path, &text, &[])
                .unwrap_or_else(|e| panic!("{section} {key} = {default}: {e:#}"))
                .config;
            assert_eq!(
                written, base,
                "{section}: writing the documented default {key} = {default} changes the scene"
            );
            checked += 1;
        }
    }
    assert!(checked >= 30, "checked {checked} documented defaults");
}
