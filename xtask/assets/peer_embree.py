"""Embree's side of `cargo xtask peer`: the same triangles and rays through Embree 4
(the `embreex` package), timed, with the hit triangle of every ray written back.

Usage: peer_embree.py DIR NAME REPEATS
Reads DIR/NAME.{vertices,faces,origins,directions}.bin (little-endian float32 / int32, three
per row), writes DIR/NAME.embree-hits.bin (int32 per ray, -1 for a miss) and prints one JSON
line: {"build_s": best build + commit, "trace_s": best trace of all rays}.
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
    build, trace, hits = [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        scene = rtcore_scene.EmbreeScene()
        TriangleMesh(scene, vertices, faces)
        # The first query commits the scene (builds its BVH).
        scene.run(origins[:1], directions[:1])
        build.append(time.perf_counter() - t0)
        t1 = time.perf_counter()
        hits = scene.run(origins, directions)
        trace.append(time.perf_counter() - t1)
    np.asarray(hits, dtype="<i4").tofile(f"{base}.embree-hits.bin")
    print(json.dumps({"build_s": min(build), "trace_s": min(trace)}))


if __name__ == "__main__":
    main()
