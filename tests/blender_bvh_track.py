# Imports a BVH with Blender's own importer and writes, as JSON, its frame range and the
# world position of the named bones' heads at every frame. Run headless by
# tests/test_blender.cpp:
#   blender -b --factory-startup --python blender_bvh_track.py -- IN.bvh OUT.json BONE...
import builtins
import json
import sys

import bpy

# Debian 12's Blender 3.4 runs its BVH importer on Python 3.11, where open() no longer
# takes the mode 'rU' the importer passes; 'r' reads the same.
_open = builtins.open
builtins.open = lambda file, mode="r", *args, **kwargs: _open(
    file, mode.replace("U", ""), *args, **kwargs)

bvh_path, out_path, *bones = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=bvh_path, update_scene_fps=True)
armature = bpy.context.object
scene = bpy.context.scene
first, last = (int(round(f)) for f in armature.animation_data.action.frame_range)
tracks = {bone: [] for bone in bones}
for frame in range(first, last + 1):
    scene.frame_set(frame)
    for bone in bones:
        p = armature.matrix_world @ armature.pose.bones[bone].head
        tracks[bone].append([p.x, p.y, p.z])
with open(out_path, "w") as out:
    json.dump({"first_frame": first, "last_frame": last,
               "fps": scene.render.fps / scene.render.fps_base, "tracks": tracks}, out)
