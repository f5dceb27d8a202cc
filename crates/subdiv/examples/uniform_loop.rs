//! Uniform Loop subdivision of a mesh file, printing counts and time; used to measure peak
//! memory (`/usr/bin/time -v`). Usage: `uniform_loop MESH LEVELS`.

use std::time::Instant;

use subtrace_mesh::{BuildOptions, io};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(levels)) = (args.get(1), args.get(2).and_then(|l| l.parse().ok())) else {
        eprintln!("usage: uniform_loop MESH LEVELS");
        std::process::exit(2);
    };
    let soup = io::read_mesh(path.as_ref()).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    let (mesh, _) = soup.build(&BuildOptions::default()).expect("mesh builds");
    let t = Instant::now();
    let s = refine_uniform(&mesh, Scheme::Loop, levels, &Creases::none());
    let dt = t.elapsed().as_secs_f64();
    let f = s.finest().mesh.num_faces();
    println!(
        "{f} triangles in {dt:.3} s: {:.2} M triangles/s",
        f as f64 / dt / 1e6
    );
}
