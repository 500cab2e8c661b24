#!/usr/bin/env python3
"""Writes the BVH fixtures of tests/test_bvh_files.cpp from the shared mocap.

Each fixture is one real motion (CMU subject 131's walk, Xia et al.'s neutral walk) as
another tool would have written it: other joint names, units, root OFFSET conventions,
channel layouts or up axis. The motion itself is the source's, frame for frame (every 4th
frame: 30 fps), so a reader that gets the convention right puts every joint where the
source does. Run from the repository root:  python3 tests/data/bvh/make_fixtures.py
Needs only the Python standard library (no numpy), and ../shared/data/mocap.
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
MOCAP = os.path.join(HERE, "..", "..", "..", "..", "shared", "data", "mocap")
STEP = 4  # every 4th source frame (120 Hz -> 30 fps), 40 frames from `first`


class Joint:
    def __init__(self, name, parent, offset, channels, end_site=False):
        self.name, self.parent, self.offset = name, parent, list(offset)
        self.channels, self.end_site = list(channels), end_site
        self.children = []


def read(path, first):
    """Joints in file order and the motion as per-joint lists of channel values."""
    words = open(path).read().split()
    joints, stack, i = [], [], 1  # after HIERARCHY
    while words[i] != "MOTION":
        w = words[i]
        if w in ("ROOT", "JOINT"):
            joints.append(Joint(words[i + 1], stack[-1] if stack else None, [0, 0, 0], []))
            i += 2
        elif w == "End":
            joints.append(Joint(stack[-1].name + "_End", stack[-1], [0, 0, 0], [], True))
            i += 2
        elif w == "{":
            stack.append(joints[-1])
            if joints[-1].parent:
                joints[-1].parent.children.append(joints[-1])
            i += 1
        elif w == "}":
            stack.pop()
            i += 1
        elif w == "OFFSET":
            stack[-1].offset = [float(x) for x in words[i + 1:i + 4]]
            i += 4
        elif w == "CHANNELS":
            n = int(words[i + 1])
            stack[-1].channels = words[i + 2:i + 2 + n]
            i += 2 + n
        else:
            raise ValueError("unexpected " + w)
    lines = open(path).read().split("\n")
    start = next(k for k, l in enumerate(lines) if l.startswith("Frame Time")) + 1
    rows = [[float(x) for x in l.split()] for l in lines[start:] if l.strip()]
    frames = []
    for row in rows[first:first + 40 * STEP:STEP]:
        values, c = {}, 0
        for j in joints:
            values[j.name] = row[c:c + len(j.channels)]
            c += len(j.channels)
        frames.append(values)
    return joints, frames


# Rotations as 3x3 nested lists.
def mul(a, b):
    return [[sum(a[r][k] * b[k][c] for k in range(3)) for c in range(3)] for r in range(3)]


def elementary(axis, degrees):
    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    return {"X": [[1, 0, 0], [0, c, -s], [0, s, c]],
            "Y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "Z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]


def rotation(channels, values):
    r = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for ch, v in zip(channels, values):
        if ch.endswith("rotation"):
            r = mul(r, elementary(ch[0], v))
    return r


def euler(r, order):
    """Angles (degrees) of r = R_order[0] R_order[1] R_order[2] (three distinct axes)."""
    i, j, k = ("XYZ".index(a) for a in order)
    s = 1 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1
    b = math.asin(max(-1.0, min(1.0, s * r[i][k])))
    a = math.atan2(-s * r[j][k], r[k][k])
    c = math.atan2(-s * r[i][j], r[i][i])
    angles = [math.degrees(x) for x in (a, b, c)]
    back = rotation([order[0] + "rotation", order[1] + "rotation", order[2] + "rotation"], angles)
    assert max(abs(back[p][q] - r[p][q]) for p in range(3) for q in range(3)) < 1e-9
    return angles


def write(path, joints, frames, frame_time, fmt_row=None):
    out = ["HIERARCHY"]

    def emit(j, depth):
        tab = "\t" * depth
        if j.end_site:
            out.append(tab + "End Site")
        else:
            out.append(tab + ("ROOT " if j.parent is None else "JOINT ") + j.name)
        out.append(tab + "{")
        out.append(tab + "\tOFFSET " + " ".join("%.6f" % v for v in j.offset))
        if not j.end_site:
            out.append(tab + "\tCHANNELS %d %s" % (len(j.channels), " ".join(j.channels)))
        for c in j.children:
            emit(c, depth + 1)
        out.append(tab + "}")

    emit(joints[0], 0)
    out += ["MOTION", "Frames: %d" % len(frames), "Frame Time: %.7f" % frame_time]
    for f in frames:
        out.append(" ".join("%.4f" % v for j in joints if not j.end_site for v in f[j.name]))
    open(path, "w").write("\n".join(out) + "\n")
    print("wrote", os.path.relpath(path), len(frames), "frames")


def rename(joints, frames, names):
    """Renames joints by `names` (old -> new, all at once: a swap of names is fine)."""
    old = [j.name for j in joints]
    for j in joints:
        j.name = j.parent.name + "_End" if j.end_site else names.get(j.name, j.name)
    for f in frames:
        values = {o: f[o] for o in old}
        f.clear()
        for o, j in zip(old, joints):
            f[j.name] = values[o]


def remove(joints, frames, name):
    """Drops a joint whose channels are all zero: its children hang from its parent,
    their offsets the sum (exact, since it never turns)."""
    j = next(x for x in joints if x.name == name)
    assert all(abs(v) < 1e-4 for f in frames for v in f[name]), name  # -0.000002 in CMU
    for c in j.children:
        c.parent = j.parent
        c.offset = [a + b for a, b in zip(j.offset, c.offset)]
    k = j.parent.children.index(j)
    j.parent.children[k:k + 1] = j.children
    joints.remove(j)


def scale(joints, frames, s):
    for j in joints:
        j.offset = [s * v for v in j.offset]
        for f in frames:
            if j.name in f:
                f[j.name] = [s * v if ch.endswith("position") else v
                             for ch, v in zip(j.channels, f[j.name])]


def rest_positions(joints):
    p = {}
    for j in joints:
        base = p[j.parent.name] if j.parent else [0, 0, 0]
        p[j.name] = [a + b for a, b in zip(base, j.offset)]
    return p


def side_names(pairs):
    names = {}
    for cmu, other in pairs:
        for side, l, s in (("Left", "L", "l"), ("Right", "R", "r")):
            names[cmu.format(side=side, l=l, s=s)] = other.format(side=side, l=l, s=s)
    return names


def cmu():
    return read(os.path.join(MOCAP, "cmu_131_01_metres.bvh"), 480)


def mixamo():
    """Mixamo through Blender: "mixamorig:" names, centimetres, the root's OFFSET its rest
    position (the rest skeleton stands on the floor) and its channels absolute."""
    joints, frames = cmu()
    for dummy in ("LHipJoint", "RHipJoint"):
        remove(joints, frames, dummy)
    names = side_names([("{side}Hip", "{side}UpLeg"), ("{side}Knee", "{side}Leg"),
                        ("{side}Ankle", "{side}Foot"), ("{side}Toe", "{side}ToeBase"),
                        ("{side}Collar", "{side}Shoulder"), ("{side}Shoulder", "{side}Arm"),
                        ("{side}Elbow", "{side}ForeArm"), ("{side}Wrist", "{side}Hand"),
                        ("{s}hand", "{side}HandMiddle1"), ("{l}Fingers", "{side}HandMiddle2"),
                        ("{l}Thumb", "{side}HandThumb1")])
    names.update({"lowerback": "Spine", "Chest": "Spine1", "Chest2": "Spine2",
                  "lowerneck": "Neck", "Neck": "Neck1"})
    rename(joints, frames, names)
    rename(joints, frames, {j.name: "mixamorig:" + j.name for j in joints if not j.end_site})
    scale(joints, frames, 100.0)
    lowest = min(p[1] for p in rest_positions(joints).values())
    joints[0].offset = [0.0, -lowest, 0.0]
    write(os.path.join(HERE, "mixamo_cm.bvh"), joints, frames, 1 / 30)


def motionbuilder():
    """MotionBuilder, every joint with 6 channels: centimetres, the root's OFFSET the take's
    first position, every joint's position channels its offset (absolute)."""
    joints, frames = read(os.path.join(MOCAP, "xia", "neutral_01_000.bvh"), 0)
    scale(joints, frames, 0.0254 / 0.45 * 100)  # CMU units to centimetres
    joints[0].offset = frames[0][joints[0].name][0:3]
    for j in joints[1:]:
        if j.end_site:
            continue
        rot = [c for c in j.channels if c.endswith("rotation")]
        for f in frames:
            f[j.name] = list(j.offset) + f[j.name]
        j.channels = ["Xposition", "Yposition", "Zposition"] + rot
    write(os.path.join(HERE, "motionbuilder_offset_cm.bvh"), joints, frames, 1 / 30)


def second_life():
    """Second Life / Poser / DAZ naming, inches, hip OFFSET zero and absolute channels."""
    joints, frames = cmu()
    names = side_names([("{l}HipJoint", "{s}Buttock"), ("{side}Hip", "{s}Thigh"),
                        ("{side}Knee", "{s}Shin"), ("{side}Ankle", "{s}Foot"),
                        ("{side}Toe", "{s}Toe"), ("{side}Collar", "{s}Collar"),
                        ("{side}Shoulder", "{s}Shldr"), ("{side}Elbow", "{s}ForeArm"),
                        ("{side}Wrist", "{s}Hand"), ("{s}hand", "{s}Mid1"),
                        ("{l}Fingers", "{s}Mid2"), ("{l}Thumb", "{s}Thumb1")])
    names.update({"Hips": "hip", "lowerback": "abdomen", "Chest": "chest", "Chest2": "chest2",
                  "lowerneck": "neck", "Neck": "neckUpper", "Head": "head"})
    rename(joints, frames, names)
    scale(joints, frames, 1 / 0.0254)
    write(os.path.join(HERE, "second_life_inches.bvh"), joints, frames, 1 / 30)


def z_up():
    """A Z-up export (3ds Max, Blender with Z up): (x, y, z)_file = (x, -z, y)_bvh.
    Offsets turn; a rotation about the BVH's y is one about the file's z, one about the
    BVH's z one about the file's -y; centimetres."""
    joints, frames = cmu()
    axis = {"X": ("X", 1), "Y": ("Z", 1), "Z": ("Y", -1)}
    for j in joints:
        x, y, z = j.offset
        j.offset = [x, -z, y]
        if j.end_site:
            continue
        new = [axis[c[0]][0] + c[1:] for c in j.channels]
        for f in frames:
            f[j.name] = [v * axis[c[0]][1] for c, v in zip(j.channels, f[j.name])]
        j.channels = new
    scale(joints, frames, 100.0)
    write(os.path.join(HERE, "z_up_cm.bvh"), joints, frames, 1 / 30)


def no_neck():
    """A skeleton without a neck joint, Unity humanoid names (Spine, Chest, UpperChest,
    Head): CMU's two neck joints fold into the head, which turns by all three."""
    joints, frames = cmu()
    for dummy in ("LHipJoint", "RHipJoint"):
        remove(joints, frames, dummy)
    by = {j.name: j for j in joints}
    lower, neck, head = by["lowerneck"], by["Neck"], by["Head"]
    order = "".join(c[0] for c in head.channels if c.endswith("rotation"))
    for f in frames:
        r = mul(mul(rotation(lower.channels, f["lowerneck"]), rotation(neck.channels, f["Neck"])),
                rotation(head.channels, f["Head"]))
        f["Head"] = euler(r, order)
        del f["lowerneck"], f["Neck"]
    head.offset = [a + b + c for a, b, c in zip(lower.offset, neck.offset, head.offset)]
    head.parent = lower.parent
    k = lower.parent.children.index(lower)
    lower.parent.children[k] = head
    joints.remove(lower)
    joints.remove(neck)
    names = side_names([("{side}Hip", "{side}UpperLeg"), ("{side}Knee", "{side}LowerLeg"),
                        ("{side}Ankle", "{side}Foot"), ("{side}Toe", "{side}Toes"),
                        ("{side}Collar", "{side}Shoulder"), ("{side}Shoulder", "{side}UpperArm"),
                        ("{side}Elbow", "{side}LowerArm"), ("{side}Wrist", "{side}Hand"),
                        ("{s}hand", "{side}MiddleProximal"),
                        ("{l}Fingers", "{side}MiddleIntermediate"),
                        ("{l}Thumb", "{side}ThumbProximal")])
    names.update({"lowerback": "Spine", "Chest": "Chest", "Chest2": "UpperChest"})
    rename(joints, frames, names)
    write(os.path.join(HERE, "no_neck_m.bvh"), joints, frames, 1 / 30)


if __name__ == "__main__":
    if not os.path.isdir(MOCAP):
        sys.exit("no shared mocap at " + MOCAP)
    mixamo()
    motionbuilder()
    second_life()
    z_up()
    no_neck()
