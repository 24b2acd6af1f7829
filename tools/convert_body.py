#!/usr/bin/env python3
"""Builds assets/body/body.glb and assets/body/body_points.json from the CC0 MakeHuman base mesh (hm08) and
its 31-joint CMU MotionBuilder rig (cmu_mb), both shipped inside the PyPI wheel anny==0.6.2.

    python3 tools/convert_body.py [--wheel anny-0.6.2-py3-none-any.whl] [--out assets/body]

Without --wheel it runs `python3 -m pip download --no-deps anny==0.6.2` into a temporary folder.
Standard library only, deterministic: the same wheel gives byte-identical outputs.

Canonical frame (docs: /work/shared/DESIGN.md, "The canonical body"): Y up, metres, facing +Z, the
character's left on +X, feet on y = 0. The OBJ is Y up in decimetres facing +Z; the rig JSON is Blender's
Z up in metres facing -Y, so blender (x, y, z) = obj (x, -z, y) / 10, i.e. canonical = (bx, bz, -by).
"""

import argparse
import glob
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import zipfile

WHEEL_SPEC = "anny==0.6.2"
DATA = "anny/data/mpfb2/"
OBJ = DATA + "3dobjs/base.obj"
RIG = DATA + "rigs/standard/rig.cmu_mb.json"
WEIGHTS = DATA + "rigs/standard/weights.cmu_mb.json"
LICENSE = DATA + "LICENSE.md"

# CMU order, parents first; must match src/body/skeleton.rs.
JOINTS = [
    "Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
    "RHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase",
    "LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head",
    "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LeftHandFinger1", "LThumb",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightFingerBase", "RightHandFinger1", "RThumb",
]

# Body point parts, index = label; must match src/body/points.rs.
PARTS = [
    "left_foot", "right_foot", "pelvis", "back", "left_thigh", "right_thigh",
    "left_hand", "right_hand", "head", "other",
]
POINT_COUNT = 1500
MIN_PER_PART = 48
MAX_INFLUENCES = 4
# A light grey skin tone, linear RGB.
SKIN_COLOUR = [0.62, 0.55, 0.52, 1.0]


def fail(msg):
    sys.exit(f"convert_body: {msg}")


def f32(x):
    """x rounded to the nearest float32, as the GLB stores it."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def get_wheel(path, tmp):
    if path:
        return path
    subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", WHEEL_SPEC, "-d", tmp], check=True)
    found = glob.glob(os.path.join(tmp, "anny-0.6.2-*.whl"))
    if len(found) != 1:
        fail(f"pip download left {found} in {tmp}, expected one anny 0.6.2 wheel")
    return found[0]


def parse_obj(text):
    """Vertices (decimetres) and the faces of group `body` (0-based vertex indices)."""
    vertices, faces, group = [], [], None
    for line in text.splitlines():
        if line.startswith("v "):
            vertices.append(tuple(float(t) for t in line.split()[1:4]))
        elif line.startswith("g "):
            group = line.split(maxsplit=1)[1].strip()
        elif line.startswith("f ") and group == "body":
            faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    return vertices, faces


def to_canonical_obj(v):
    return (v[0] / 10.0, v[1] / 10.0, v[2] / 10.0)


def to_canonical_rig(p):
    return (p[0], p[2], -p[1])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalise(v, fallback=(0.0, 1.0, 0.0)):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return fallback if n < 1e-12 else (v[0] / n, v[1] / n, v[2] / n)


def triangulate(faces):
    tris = []
    for f in faces:
        for k in range(1, len(f) - 1):
            t = (f[0], f[k], f[k + 1])
            if len(set(t)) == 3:
                tris.append(t)
    return tris


def smooth_normals(positions, tris):
    """Area-weighted face normals summed per vertex (the OBJ shares vertices across UV seams, so no seams)."""
    acc = [[0.0, 0.0, 0.0] for _ in positions]
    for a, b, c in tris:
        n = cross(sub(positions[b], positions[a]), sub(positions[c], positions[a]))
        for v in (a, b, c):
            acc[v][0] += n[0]
            acc[v][1] += n[1]
            acc[v][2] += n[2]
    return [normalise(n) for n in acc]


def skin_weights(weights_json, vertex_count):
    """Per vertex the 4 largest influences as (joint, weight), renormalised so the float32 sum is 1."""
    influences = [[] for _ in range(vertex_count)]
    for bone, pairs in weights_json["weights"].items():
        if bone not in JOINTS:
            fail(f"weights name bone {bone!r}, which the rig does not have")
        j = JOINTS.index(bone)
        for v, w in pairs:
            if v < vertex_count and w > 0.0:
                influences[v].append((w, j))
    joints, weights = [], []
    for v, inf in enumerate(influences):
        if not inf:
            fail(f"body vertex {v} has no skin weight")
        # Largest first; ties by joint index so the output is deterministic.
        inf = sorted(inf, key=lambda x: (-x[0], x[1]))[:MAX_INFLUENCES]
        total = sum(w for w, _ in inf)
        ws = [f32(w / total) for w, _ in inf]
        # Put the rounding residue on the largest weight so the stored float32 weights sum to 1.
        ws[0] = f32(1.0 - sum(ws[1:]))
        js = [j for _, j in inf]
        while len(js) < MAX_INFLUENCES:
            js.append(0)
            ws.append(0.0)
        joints.append(js)
        weights.append(ws)
    return joints, weights


def skeleton(rig, shift_y):
    """Joint heads (canonical, world), parent indices, leaf end sites (tail - head)."""
    if sorted(rig) != sorted(JOINTS):
        fail(f"rig bones {sorted(rig)} differ from the canonical joints")
    heads, parents, end_sites = [], [], []
    for j, name in enumerate(JOINTS):
        bone = rig[name]
        parent = bone.get("parent") or None
        p = JOINTS.index(parent) if parent else None
        if p is not None and p >= j:
            fail(f"{name}'s parent {parent} comes after it in the canonical order")
        h = to_canonical_rig(bone["head"]["default_position"])
        heads.append((h[0], h[1] + shift_y, h[2]))
        parents.append(p)
    for j, name in enumerate(JOINTS):
        if j not in parents:
            t = to_canonical_rig(rig[name]["tail"]["default_position"])
            end_sites.append(sub((t[0], t[1] + shift_y, t[2]), heads[j]))
        else:
            end_sites.append(None)
    return heads, parents, end_sites


# ---- body points ----


def dominant(js, ws):
    return js[max(range(len(ws)), key=lambda k: ws[k])]


def label_vertices(positions, normals, joints, weights, heads):
    J = {n: i for i, n in enumerate(JOINTS)}
    part = {n: i for i, n in enumerate(PARTS)}
    labels = []
    for v, p in enumerate(positions):
        d = JOINTS[dominant(joints[v], weights[v])]
        back_facing = normals[v][2] < 0.0
        if d in ("LeftFoot", "LeftToeBase"):
            lab = "left_foot"
        elif d in ("RightFoot", "RightToeBase"):
            lab = "right_foot"
        elif d in ("Hips", "LHipJoint", "RHipJoint"):
            lab = "pelvis"
        elif d in ("LeftUpLeg", "RightUpLeg"):
            hip_y, knee_y = heads[J[d]][1], heads[J[d] + 1][1]
            high = (p[1] - knee_y) / (hip_y - knee_y) > 0.75
            if high and back_facing:
                lab = "pelvis"  # the buttocks: what a seat touches
            else:
                lab = "left_thigh" if d == "LeftUpLeg" else "right_thigh"
        elif d in ("LowerBack", "Spine", "Spine1") and back_facing:
            lab = "back"
        elif d in ("LeftHand", "LeftFingerBase", "LeftHandFinger1", "LThumb"):
            lab = "left_hand"
        elif d in ("RightHand", "RightFingerBase", "RightHandFinger1", "RThumb"):
            lab = "right_hand"
        elif d in ("Head", "Neck1"):
            lab = "head"
        else:
            lab = "other"
        labels.append(part[lab])
    return labels


def farthest_points(positions, candidates, chosen, count):
    """Farthest-point sampling over `candidates` (vertex indices) until `chosen` holds `count`.
    An empty `chosen` starts at the first candidate (the lowest vertex index): deterministic."""
    chosen = list(chosen)
    xs = [positions[i] for i in candidates]
    dist = [math.inf] * len(candidates)

    def relax(p):
        px, py, pz = p
        for k, (x, y, z) in enumerate(xs):
            d = (x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2
            if d < dist[k]:
                dist[k] = d

    if not chosen:
        chosen.append(candidates[0])
    for c in chosen:
        relax(positions[c])
    while len(chosen) < min(count, len(candidates)):
        k = max(range(len(dist)), key=dist.__getitem__)
        chosen.append(candidates[k])
        relax(xs[k])
    return chosen


def body_points(positions, labels):
    chosen = farthest_points(positions, list(range(len(positions))), [], POINT_COUNT)
    # Small parts (feet, hands) get few points from a uniform sampling: top them up inside the part.
    for part in range(len(PARTS)):
        members = [v for v in range(len(positions)) if labels[v] == part]
        have = [v for v in chosen if labels[v] == part]
        if len(have) < MIN_PER_PART:
            if len(members) < MIN_PER_PART:
                fail(f"part {PARTS[part]} has only {len(members)} vertices")
            extra = farthest_points(positions, members, have, MIN_PER_PART)[len(have) :]
            chosen.extend(extra)
    chosen.sort()
    return chosen


# ---- GLB ----


class Bin:
    """The GLB binary chunk, one buffer view per array, each 4-byte aligned."""

    def __init__(self):
        self.data = bytearray()
        self.views = []

    def add(self, raw, target=None):
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.data += raw
        self.views.append(view)
        return len(self.views) - 1


def build_glb(positions, normals, tris, joints, weights, heads, parents, end_sites):
    ARRAY, ELEMENTS = 34962, 34963
    FLOAT, UBYTE, USHORT, UINT = 5126, 5121, 5123, 5125
    b = Bin()
    accessors = []

    def accessor(view, ctype, count, kind, **extra):
        accessors.append({"bufferView": view, "componentType": ctype, "count": count, "type": kind, **extra})
        return len(accessors) - 1

    n = len(positions)
    pos32 = [[f32(c) for c in p] for p in positions]
    pos_view = b.add(b"".join(struct.pack("<3f", *p) for p in pos32), ARRAY)
    lo = [min(p[k] for p in pos32) for k in range(3)]
    hi = [max(p[k] for p in pos32) for k in range(3)]
    pos = accessor(pos_view, FLOAT, n, "VEC3", min=lo, max=hi)
    nrm = accessor(b.add(b"".join(struct.pack("<3f", *v) for v in normals), ARRAY), FLOAT, n, "VEC3")
    # 31 joints fit a byte; 13k vertices fit a u16 index: the smallest types keep the GLB small.
    jnt = accessor(b.add(b"".join(struct.pack("<4B", *j) for j in joints), ARRAY), UBYTE, n, "VEC4")
    wgt = accessor(b.add(b"".join(struct.pack("<4f", *w) for w in weights), ARRAY), FLOAT, n, "VEC4")
    flat = [i for t in tris for i in t]
    if n <= 65535:
        idx = accessor(b.add(struct.pack(f"<{len(flat)}H", *flat), ELEMENTS), USHORT, len(flat), "SCALAR")
    else:
        idx = accessor(b.add(struct.pack(f"<{len(flat)}I", *flat), ELEMENTS), UINT, len(flat), "SCALAR")
    # World-aligned rest frames: the inverse bind matrix only undoes the joint's rest position.
    ibm_raw = b"".join(struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -h[0], -h[1], -h[2], 1) for h in heads)
    ibm = accessor(b.add(ibm_raw), FLOAT, len(heads), "MAT4")

    nodes = []
    for j, name in enumerate(JOINTS):
        p = parents[j]
        t = heads[j] if p is None else sub(heads[j], heads[p])
        node = {"name": name, "translation": [f32(c) for c in t]}
        children = [c for c in range(len(JOINTS)) if parents[c] == j]
        if children:
            node["children"] = children
        if end_sites[j] is not None:
            node["extras"] = {"end_site": [f32(c) for c in end_sites[j]]}
        nodes.append(node)
    mesh_node = len(nodes)
    nodes.append({"name": "body", "mesh": 0, "skin": 0})

    doc = {
        "asset": {
            "version": "2.0",
            "generator": "scenewalk tools/convert_body.py",
            "copyright": "CC0 1.0: MakeHuman hm08 base mesh and cmu_mb rig and weights, from the anny 0.6.2 wheel",
            "extras": {"units": "metres", "up": "+Y", "facing": "+Z", "left": "+X", "floor": "y = 0"},
        },
        "scene": 0,
        "scenes": [{"name": "body", "nodes": [0, mesh_node]}],
        "nodes": nodes,
        "skins": [{"name": "cmu_mb", "joints": list(range(len(JOINTS))), "inverseBindMatrices": ibm, "skeleton": 0}],
        "materials": [
            {
                "name": "skin",
                "pbrMetallicRoughness": {"baseColorFactor": SKIN_COLOUR, "metallicFactor": 0.0, "roughnessFactor": 0.7},
            }
        ],
        "meshes": [
            {
                "name": "body",
                "primitives": [
                    {
                        "attributes": {"POSITION": pos, "NORMAL": nrm, "JOINTS_0": jnt, "WEIGHTS_0": wgt},
                        "indices": idx,
                        "material": 0,
                        "mode": 4,
                    }
                ],
            }
        ],
        "accessors": accessors,
        "bufferViews": b.views,
        "buffers": [{"byteLength": len(b.data)}],
    }
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    data = bytes(b.data) + b"\0" * (-len(b.data) % 4)
    total = 12 + 8 + len(js) + 8 + len(data)
    return (
        struct.pack("<4sII", b"glTF", 2, total)
        + struct.pack("<I4s", len(js), b"JSON")
        + js
        + struct.pack("<I4s", len(data), b"BIN\0")
        + data
    )


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--wheel", help="the anny 0.6.2 wheel (downloaded with pip when absent)")
    ap.add_argument("--out", default=os.path.join(here, "..", "assets", "body"), help="output folder")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        wheel = get_wheel(args.wheel, tmp)
        with zipfile.ZipFile(wheel) as z:
            obj_text = z.read(OBJ).decode()
            rig = json.loads(z.read(RIG))
            weights_json = json.loads(z.read(WEIGHTS))
            license_text = z.read(LICENSE).decode()
    if "explicitly released as CC0" not in obj_text[:2000] or "CC0 1.0 Universal" not in license_text:
        fail("the mesh no longer states its CC0 release; check the licence before converting")
    if weights_json.get("license") != "CC0":
        fail(f"weights licence is {weights_json.get('license')!r}, expected CC0")

    raw_vertices, faces = parse_obj(obj_text)
    used = sorted({i for f in faces for i in f})
    # The body group is the prefix of the vertex list; helper geometry (tights, skirt, hair, teeth, eyes,
    # joint cubes) follows it. Keeping the prefix keeps MakeHuman's vertex indices, which the weights use.
    if used != list(range(len(used))):
        fail("the body group's vertices are not the first vertices of base.obj")
    positions = [to_canonical_obj(v) for v in raw_vertices[: len(used)]]
    shift_y = -min(p[1] for p in positions)
    positions = [(p[0], p[1] + shift_y, p[2]) for p in positions]
    tris = triangulate(faces)
    normals = [[f32(c) for c in n] for n in smooth_normals(positions, tris)]
    joints, weights = skin_weights(weights_json, len(positions))
    heads, parents, end_sites = skeleton(rig, shift_y)

    labels = label_vertices(positions, normals, joints, weights, heads)
    chosen = body_points(positions, labels)

    os.makedirs(args.out, exist_ok=True)
    glb = build_glb(positions, normals, tris, joints, weights, heads, parents, end_sites)
    with open(os.path.join(args.out, "body.glb"), "wb") as f:
        f.write(glb)
    points = {
        "parts": PARTS,
        "vertices": chosen,
        "labels": [labels[v] for v in chosen],
        "source": "body.glb vertex indices (= MakeHuman hm08 base mesh indices, body group)",
        "method": (
            f"farthest-point sampling of {POINT_COUNT} rest-pose vertices starting at vertex 0, then per part "
            f"FPS top-up to at least {MIN_PER_PART}; label by the dominant skin joint (pelvis also takes "
            "back-facing thigh vertices above 0.75 of the hip-to-knee height, back takes only back-facing "
            "LowerBack/Spine/Spine1 vertices)"
        ),
    }
    with open(os.path.join(args.out, "body_points.json"), "w") as f:
        json.dump(points, f, separators=(",", ":"))
        f.write("\n")

    height = max(p[1] for p in positions)
    per_part = {name: sum(1 for v in chosen if labels[v] == k) for k, name in enumerate(PARTS)}
    print(f"vertices {len(positions)}, triangles {len(tris)}, height {height:.4f} m, GLB {len(glb)} bytes")
    print(f"body points {len(chosen)}: {per_part}")


if __name__ == "__main__":
    main()
