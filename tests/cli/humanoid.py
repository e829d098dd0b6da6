#!/usr/bin/env python3
"""Writes a generated humanoid skeleton for the retarget tests: 26 joints (the hips, two
spine joints, neck, head, shoulders, arms, hands, legs, feet, toes and end sites), Y up,
facing +Z, its left on +X.

  humanoid.py OUT.json [--names mixamo|humanik|unreal|none] [--pose t|a] [--height H]
              [--legs F] [--rolls SEED]
      the skeleton JSON of marey rig (docs/weights.md); --rolls gives every joint an
      arbitrary rest rotation (the offsets expressed in it), as exporters' bone rolls do.
  humanoid.py OUT.bvh [--names ...] [--pose ...] [--height H] [--legs F] [--frames N]
      a BVH with a walk of N frames at 120 Hz (N = 1: the rest pose alone): the hips go
      forward along +Z, the legs and arms swing about X, the knees bend in the swing.

--height is the hips' height (default 0.95), --legs the share of it the thigh and shin
take (default 0.86); arms and torso follow the height."""
import math
import random
import sys

NAMES = {
    "mixamo": ["Armature", "mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Neck",
               "mixamorig:Head", "mixamorig:HeadTop_End",
               "mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand",
               "mixamorig:LeftHandMiddle1",
               "mixamorig:RightShoulder", "mixamorig:RightArm", "mixamorig:RightForeArm", "mixamorig:RightHand",
               "mixamorig:RightHandMiddle1",
               "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot", "mixamorig:LeftToeBase",
               "mixamorig:LeftToe_End",
               "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot", "mixamorig:RightToeBase",
               "mixamorig:RightToe_End"],
    "unreal": ["root", "pelvis", "spine_01", "spine_02", "neck_01", "head", "head_end",
               "clavicle_l", "upperarm_l", "lowerarm_l", "hand_l", "middle_01_l",
               "clavicle_r", "upperarm_r", "lowerarm_r", "hand_r", "middle_01_r",
               "thigh_l", "calf_l", "foot_l", "ball_l", "ball_end_l",
               "thigh_r", "calf_r", "foot_r", "ball_r", "ball_end_r"],
}
NAMES["humanik"] = [n.replace("mixamorig:", "") for n in NAMES["mixamo"]]
NAMES["humanik"][0] = "Reference"
NAMES["none"] = ["j%d" % i for i in range(27)]

PARENTS = [-1, 0, 1, 2, 3, 4, 5,
           3, 7, 8, 9, 10,
           3, 12, 13, 14, 15,
           1, 17, 18, 19, 20,
           1, 22, 23, 24, 25]


def positions(height, legs, a_pose):
    h = height
    torso = 0.58 * h
    p = [None] * 27
    p[0] = (0.0, 0.0, 0.0)
    p[1] = (0.0, h, 0.0)
    p[2] = (0.0, h + 0.15 * torso, -0.01 * h)
    p[3] = (0.0, h + 0.55 * torso, 0.0)
    p[4] = (0.0, h + torso, 0.0)
    p[5] = (0.0, h + 1.1 * torso, 0.01 * h)
    p[6] = (0.0, h + 1.4 * torso, 0.01 * h)
    c, s = (math.sqrt(0.5), -math.sqrt(0.5)) if a_pose else (1.0, 0.0)
    arm1, arm2 = 0.30 * h, 0.27 * h
    for side, o in ((1.0, 0), (-1.0, 5)):
        y = h + 0.9 * torso
        p[7 + o] = (side * 0.03 * h, y, 0.0)
        ux = side * 0.19 * h
        p[8 + o] = (ux, y, 0.0)
        p[9 + o] = (ux + side * c * arm1, y + s * arm1, 0.0)
        p[10 + o] = (ux + side * c * (arm1 + arm2), y + s * (arm1 + arm2), 0.0)
        p[11 + o] = (ux + side * c * (arm1 + arm2 + 0.08 * h), y + s * (arm1 + arm2 + 0.08 * h), 0.0)
    ankle = 0.085 * h
    thigh, shin = 0.52 * legs * h, 0.48 * legs * h
    drop = h - ankle - thigh - shin
    for side, o in ((1.0, 0), (-1.0, 5)):
        x = side * 0.1 * h
        p[17 + o] = (x, h - drop, 0.0)
        p[18 + o] = (x, h - drop - thigh, 0.012 * h)
        p[19 + o] = (x, ankle, 0.0)
        p[20 + o] = (x, 0.3 * ankle, 0.15 * h)
        p[21 + o] = (x, 0.3 * ankle, 0.2 * h)
    return p


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qconj(q):
    return (-q[0], -q[1], -q[2], q[3])


def qrot(q, v):
    r = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), qconj(q))
    return r[:3]


def write_json(out, names, p, seed):
    rng = random.Random(seed)
    w = []
    for _ in range(27):
        if seed is None:
            w.append((0.0, 0.0, 0.0, 1.0))
            continue
        ax = [rng.uniform(-1, 1) for _ in range(3)]
        n = math.sqrt(sum(a * a for a in ax)) or 1.0
        ang = rng.uniform(-3.0, 3.0)
        s = math.sin(ang / 2)
        w.append((ax[0] / n * s, ax[1] / n * s, ax[2] / n * s, math.cos(ang / 2)))
    lines = []
    # The root node is left out (the hips are the root): a body mesh weighted to a root
    # that never moves would stay behind when the hips move.
    for i in range(1, 27):
        par = PARENTS[i] if i > 1 else -1
        if par < 0:
            t, r = p[i], w[i]
        else:
            inv = qconj(w[par])
            t = qrot(inv, tuple(p[i][k] - p[par][k] for k in range(3)))
            r = qmul(inv, w[i])
        pj = "null" if par < 0 else '"%s"' % names[par]
        lines.append('  {"name": "%s", "parent": %s, "translation": [%.7f, %.7f, %.7f], '
                     '"rotation": [%.7f, %.7f, %.7f, %.7f]}' % ((names[i], pj) + tuple(t) + tuple(r)))
    with open(out, "w") as f:
        f.write('{"joints": [\n' + ",\n".join(lines) + "\n]}\n")


def write_bvh(out, names, p, frames):
    # The root node is left out: BVH starts at the hips; end sites are the leaves.
    children = {i: [] for i in range(27)}
    for i in range(2, 27):
        children[PARENTS[i]].append(i)
    order = []
    text = ["HIERARCHY"]

    def emit(i, depth):
        ind = "\t" * depth
        off = p[i] if i == 1 else tuple(p[i][k] - p[PARENTS[i]][k] for k in range(3))
        if not children[i]:
            text.append(ind + "End Site")
            text.append(ind + "{")
            text.append(ind + "\tOFFSET %.6f %.6f %.6f" % off)
            text.append(ind + "}")
            return
        text.append(ind + ("ROOT " if i == 1 else "JOINT ") + names[i])
        text.append(ind + "{")
        text.append(ind + "\tOFFSET %.6f %.6f %.6f" % off)
        if i == 1:
            text.append(ind + "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            text.append(ind + "\tCHANNELS 3 Zrotation Xrotation Yrotation")
        order.append(i)
        for c in children[i]:
            emit(c, depth + 1)
        text.append(ind + "}")

    emit(1, 0)
    text.append("MOTION")
    text.append("Frames: %d" % frames)
    text.append("Frame Time: 0.0083333")
    h = p[1][1]
    for f in range(frames):
        t = f / 120.0
        ph = 2 * math.pi * t  # one step cycle per second
        vals = []
        for i in order:
            rx = 0.0
            if i == 1:
                vals += [0.0, h - 0.03 * h + 0.01 * h * math.cos(2 * ph), 0.6 * h * t]
            if i in (17, 22):  # thighs swing
                rx = (-25.0 if i == 17 else 25.0) * math.sin(ph)
            if i in (18, 23):  # knees bend while the leg swings forward
                phase = ph if i == 18 else ph + math.pi
                rx = 30.0 * max(0.0, math.sin(phase + 0.6))
            if i in (8, 13):  # arms swing opposite to the legs
                rx = (20.0 if i == 8 else -20.0) * math.sin(ph)
            vals += [0.0, rx, 0.0]
        text.append(" ".join("%.5f" % v for v in vals))
    with open(out, "w") as f:
        f.write("\n".join(text) + "\n")


def main(argv):
    out = None
    names, pose, height, legs, seed, frames = "mixamo", "t", 0.95, 0.86, None, 240
    i = 1
    while i < len(argv):
        a = argv[i]
        if a in ("--names", "--pose", "--height", "--legs", "--rolls", "--frames"):
            v = argv[i + 1]
            i += 2
            if a == "--names": names = v
            elif a == "--pose": pose = v
            elif a == "--height": height = float(v)
            elif a == "--legs": legs = float(v)
            elif a == "--rolls": seed = int(v)
            else: frames = int(v)
            continue
        out = a
        i += 1
    p = positions(height, legs, pose == "a")
    if out.endswith(".bvh"):
        write_bvh(out, NAMES[names], p, frames)
    else:
        write_json(out, NAMES[names], p, seed)


if __name__ == "__main__":
    main(sys.argv)
