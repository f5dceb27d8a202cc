"""Embree's side of `cargo xtask peer`: the same triangles and rays through Embree 4
(the `embreex` package), timed, with the hit triangle of every ray written back.

Usage: peer_embree.py DIR NAME REPEATS
Reads DIR/NAME.{vertices,faces,origins,directions}.bin (little-endian float32 / int32, three
per row) and builds the scene REPEATS times, then prints one JSON line: {"build_s": best
build + commit}. Then, for each line "trace" on standard input, it traces every ray once and
prints {"trace_s": seconds}, so that the caller can alternate its own traces with Embree's
on a machine whose load drifts. At the end of input it writes DIR/NAME.embree-hits.bin
(int32 per ray, -1 for a miss).
"""
import json
import sys
import time

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh


def load(path, dtype):
    return np.fromfile(path, dtype=dtype).reshape(-1, 3)


def main():
    folder, name, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
    base = f"{folder}/{name}"
    vertices = load(f"{base}.vertices.bin", "<f4")
    faces = load(f"{base}.faces.bin", "<i4")
    origins = np.ascontiguousarray(load(f"{base}.origins.bin", "<f4"))
    directions = np.ascontiguousarray(load(f"{base}.directions.bin", "<f4"))
    build, scene = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene, vertices, faces)
        # The first query commits the scene (builds its BVH).
        scene.run(origins[:1], directions[:1])
        build.append(time.perf_counter() - t0)
    print(json.dumps({"build_s": min(build)}), flush=True)
    hits = None
    for line in sys.stdin:
        if line.strip() != "trace":
            sys.exit(f"peer_embree.py: unknown request {line.strip()!r}")
        t1 = time.perf_counter()
        hits = scene.run(origins, directions)
        print(json.dumps({"trace_s": time.perf_counter() - t1}), flush=True)
    if hits is None:
        hits = scene.run(origins, directions)
    np.asarray(hits, dtype="<i4").tofile(f"{base}.embree-hits.bin")

if __name__ == "__main__":
    main()
