"""Cycles' side of `cargo xtask cycles`: one mesh rendered by Blender's Cycles (the `bpy`
package) with a Subdivision Surface modifier and adaptive subdivision at a dicing rate of
`PIXELS` pixels (Blender's default is 1), CPU, one sample, one directional light, from a
pinhole camera given as subtrace's scene gives it.

Usage: cycles_render.py MESH EYE TARGET UP FOV_DEG WIDTH HEIGHT LIGHT_DIR PIXELS THREADS OUT
EYE, TARGET, UP and LIGHT_DIR are "x,y,z" in subtrace's world; the mesh is imported without
any change of axes. Prints one JSON line: {"render_s": the render call's wall time,
"peak_rss_bytes": the process's peak resident set, "blender": version}.
"""
import json
import math
import resource
import sys
import time

import bpy
from mathutils import Matrix, Vector


def vec(s):
    return Vector(tuple(float(x) for x in s.split(",")))


def main():
    mesh, eye, target, up, fov, width, height, light, pixels, threads, out = sys.argv[1:12]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.render.resolution_x = int(width)
    scene.render.resolution_y = int(height)
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = int(threads)
    scene.render.filepath = out
    scene.render.image_settings.file_format = "PNG"

    # subtrace's coordinates as they are (Blender's OBJ importer turns y-up into z-up by
    # default).
    bpy.ops.wm.obj_import(filepath=mesh, forward_axis="Y", up_axis="Z")
    obj = bpy.context.selected_objects[0]
    mod = obj.modifiers.new("subdivision", "SUBSURF")
    mod.use_adaptive_subdivision = True
    mod.adaptive_space = "PIXEL"
    mod.adaptive_pixel_size = float(pixels)
    bpy.ops.object.shade_smooth()

    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = math.radians(float(fov))
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = vec(eye)
    # A Blender camera looks along its local -Z, with +Y up and +X to the right.
    forward = (vec(target) - vec(eye)).normalized()
    right = forward.cross(vec(up)).normalized()
    true_up = right.cross(forward)
    cam.rotation_mode = "QUATERNION"
    cam.rotation_quaternion = Matrix((right, true_up, -forward)).transposed().to_quaternion()
    scene.camera = cam

    sun_data = bpy.data.lights.new("sun", "SUN")
    sun_data.energy = 3.0
    sun = bpy.data.objects.new("sun", sun_data)
    scene.collection.objects.link(sun)
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = vec(light).to_track_quat("-Z", "Y")  # shines along its -Z

    t0 = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    render_s = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"render_s": render_s, "peak_rss_bytes": peak,
                      "blender": bpy.app.version_string}))


if __name__ == "__main__":
    main()
