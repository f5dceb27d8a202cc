//! End to end: `xtask render-suite` and `xtask bless` on a tiny suite in a temporary folder:
//! a missing reference fails, bless writes it, then the suite passes; a changed reference
//! fails; render-suite never writes references; the report is complete and self-contained.

use std::path::{Path, PathBuf};
use std::process::Command;

fn xtask(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("xtask-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn setup(dir: &Path) -> PathBuf {
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/meshes/octahedron.obj");
    std::fs::write(
        dir.join("octa.toml"),
        format!(
            "[camera]\neye = [0.0, 0.5, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov_deg = 40\n\
             [[objects]]\nmesh = {:?}\n[[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1.0, -0.5]\n\
             [output]\npath = \"unused.png\"\nwidth = 48\nheight = 32\n",
            mesh.display().to_string()
        ),
    )
    .unwrap();
    let suite = dir.join("tiny.toml");
    std::fs::write(
        &suite,
        "[suite]\ndescription = \"test\"\nuniform_budget_mib = 256\n\
         [[scenes]]\nscene = \"octa.toml\"\n\
         [[scenes]]\nscene = \"octa.toml\"\nname = \"octa-butterfly\"\nset = [\"subdivision.scheme=butterfly\"]\n\
         [sweep]\nscene = \"octa.toml\"\nsizes = [[16, 12], [32, 24]]\n",
    )
    .unwrap();
    suite
}

#[test]
fn missing_then_blessed_then_changed_references() {
    let dir = tempdir("suite");
    let suite = setup(&dir);
    let suite = suite.to_str().unwrap();
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();

    // No references yet: the report is written, the run fails and says how to fix it.
    let (code, err) = xtask(&["render-suite", "--suite", suite, "--out", out_s]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("run `cargo xtask bless`"), "{err}");
    let reference = dir.join("octa.tiny.ref.png");
    assert!(
        !reference.exists(),
        "render-suite must not write references"
    );

    // bless writes both references (named by the suite), and only it.
    let (code, err) = xtask(&["bless", "--suite", suite]);
    assert_eq!(code, 0, "{err}");
    assert!(reference.is_file());
    assert!(dir.join("octa-butterfly.ref.png").is_file());
    let blessed = std::fs::read(&reference).unwrap();

    let (code, err) = xtask(&["render-suite", "--suite", suite, "--out", out_s]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(&reference).unwrap(), blessed);

    // The report: JSON with every scene matching and a uniform comparison, Markdown, and
    // a self-contained HTML page (every image embedded, no file links).
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let scenes = json["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 2);
    for s in scenes {
        assert_eq!(s["reference"]["status"], "match", "{s}");
        assert!(s["uniform"]["level"].as_u64().is_some(), "{s}");
        let d = &s["uniform"]["difference"];
        assert!(d["mean"].as_f64().unwrap() < 0.05, "{s}");
        assert!(
            !s["adaptive"]["objects"][0]["iterations"]
                .as_array()
                .unwrap()
                .is_empty()
        );
    }
    assert_eq!(json["sweep"]["points"].as_array().unwrap().len(), 2);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let embedded = html.matches("src=\"data:image/png;base64,").count();
    // 2 scenes × (adaptive, level, uniform, two differences) + 4 plots.
    assert_eq!(embedded, 2 * 5 + 4, "images embedded in index.html");
    assert!(
        !html.contains("src=\"octa"),
        "index.html must not link files"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("All 2 scenes match their references"), "{md}");
    for p in ["iterations", "phases", "memory", "resolution"] {
        let bytes = std::fs::read(out.join(format!("plots/{p}.png"))).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{p}");
    }

    // A reference that differs (here: an inverted image) fails with the figures.
    let img = image::open(&reference).unwrap().to_rgb8();
    let mut inverted = img.clone();
    for p in inverted.pixels_mut() {
        p.0 = p.0.map(|c| 255 - c);
    }
    inverted.save(&reference).unwrap();
    let (code, err) = xtask(&["render-suite", "--suite", suite, "--out", out_s]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("octa.tiny: reference Mismatch"), "{err}");
    assert!(err.contains("of pixels differ by more than 1/255"), "{err}");

    // A reference of another size fails too.
    image::RgbImage::new(4, 4).save(&reference).unwrap();
    let (code, err) = xtask(&["render-suite", "--suite", suite, "--out", out_s]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("differ in size"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_suites_and_outputs_are_refused_with_clear_errors() {
    let dir = tempdir("bad");
    let suite = setup(&dir);
    let suite = suite.to_str().unwrap();
    // An output folder holding something other than a report is not written into.
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let (code, err) = xtask(&[
        "render-suite",
        "--suite",
        suite,
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("not empty and holds no earlier report"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
    // bless of an unknown scene name lists the names.
    let (code, err) = xtask(&["bless", "--suite", suite, "--only", "nope"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no scene named 'nope'") && err.contains("octa.tiny, octa-butterfly"),
        "{err}"
    );
    // A suite file with a typo names the file and line.
    let typo = dir.join("typo.toml");
    std::fs::write(&typo, "[[scenes]]\nscene = \"octa.toml\"\nthreshhold = 1\n").unwrap();
    let (code, err) = xtask(&["render-suite", "--suite", typo.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("typo.toml:3:1:"), "{err}");
    let (code, err) = xtask(&["render-suite", "--suite", "nonesuch"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("nonesuch.toml: cannot read the suite"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
