"""Independent forward kinematics for the motion importers of the Rust crate.

Small numpy parsers written from the format specs (BVH: Biovision hierarchy; ASF/AMC: the Acclaim
skeleton and motion files as CMU and HDM05 use them), compared with `scenewalk motion fk --json`
within 1e-4 m. The binary is $SCENEWALK_BIN if set, else `cargo run --quiet --` in the repo root.
"""

import json
import os
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
DATA = REPO.parent / "shared" / "data"
TOL_M = 1e-4

pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason=f"{DATA} is absent")


def scenewalk_fk(path, frames, extra=()):
    cmd = shlex.split(os.environ["SCENEWALK_BIN"]) if os.environ.get("SCENEWALK_BIN") else ["cargo", "run", "--quiet", "--"]
    args = ["motion", "fk", str(path), "--frames", ",".join(map(str, frames)), "--json", *extra]
    out = subprocess.run(cmd + args, cwd=REPO, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def rot(axis, degrees):
    """Right-handed rotation matrix about x (0), y (1) or z (2)."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


# --- BVH ---------------------------------------------------------------------------------------


def parse_bvh(text):
    """Joints as dicts (name, parent, offset, channels) in file order, and the frame table."""
    head, motion = text.split("MOTION", 1)
    tokens = head.split()
    joints, stack, i = [], [], 0
    while i < len(tokens):
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            joints.append({"name": tokens[i + 1], "parent": stack[-1] if stack else None, "channels": []})
            stack.append(len(joints) - 1)
            i += 3  # name, '{'
        elif t == "End":
            stack.append(None)
            i += 3  # 'Site', '{'
        elif t == "OFFSET":
            if stack[-1] is not None:
                joints[stack[-1]]["offset"] = np.array(tokens[i + 1 : i + 4], dtype=float)
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]]["channels"] = tokens[i + 2 : i + 2 + n]
            i += 2 + n
        elif t == "}":
            stack.pop()
            i += 1
        else:
            i += 1  # HIERARCHY
    lines = [line for line in motion.strip().splitlines() if line.strip()]
    n_frames = int(lines[0].split(":")[1])
    frame_time = float(lines[1].split(":")[1])
    table = np.array([[float(v) for v in line.split()] for line in lines[2 : 2 + n_frames]])
    return joints, 1.0 / frame_time, table


def bvh_positions(joints, row, scale):
    """World joint positions: each joint is T(offset, position channels replace components) * R, with
    rotation channels applied as intrinsic rotations in the listed order."""
    world_r, world_t, out, k = [], [], [], 0
    for j in joints:
        t = j["offset"].copy()
        r = np.eye(3)
        for ch in j["channels"]:
            axis = "XYZ".index(ch[0])
            if ch.endswith("position"):
                t[axis] = row[k]
            else:
                r = r @ rot(axis, row[k])
            k += 1
        if j["parent"] is None:
            wr, wt = r, t
        else:
            p = j["parent"]
            wr, wt = world_r[p] @ r, world_t[p] + world_r[p] @ t
        world_r.append(wr)
        world_t.append(wt)
        out.append(wt * scale)
    return np.array(out)


def test_bandai_bvh_world_positions():
    path = DATA / "bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh"
    joints, fps, table = parse_bvh(path.read_text())
    frames = [0, 10, 50, len(table) - 1]
    got = scenewalk_fk(path, frames)
    assert got["joints"] == [j["name"] for j in joints]
    assert got["parents"] == [j["parent"] for j in joints]
    assert abs(got["fps"] - fps) < 1e-3
    for f in frames:
        ours = bvh_positions(joints, table[f], 0.01)  # Bandai is centimetres
        theirs = np.array(got["frames"][str(f)])
        assert np.abs(ours - theirs).max() < TOL_M, f"frame {f}: {np.abs(ours - theirs).max()} m"


# --- ASF / AMC ---------------------------------------------------------------------------------


def parse_asf(text):
    sections, current = {}, None
    for line in text.splitlines():
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0].startswith(":"):
            current = words[0][1:]
            sections[current] = [words[1:]] if len(words) > 1 else []
        elif current:
            sections[current].append(words)
    units = {w[0]: w[1] for w in sections.get("units", []) if len(w) > 1}
    length = float(units.get("length", 1.0))
    degrees = units.get("angle", "deg") == "deg"
    root = {w[0]: w[1:] for w in sections["root"]}
    bones, bone = {}, None
    for w in sections["bonedata"]:
        if w[0] == "begin":
            bone = {"dof": [], "axis": np.zeros(3), "order": "XYZ"}
        elif w[0] == "end":
            bones[bone["name"]] = bone
        elif w[0] == "name":
            bone["name"] = w[1]
        elif w[0] == "direction":
            d = np.array(w[1:4], dtype=float)
            bone["direction"] = d / np.linalg.norm(d)
        elif w[0] == "length":
            bone["length"] = float(w[1])
        elif w[0] == "axis":
            bone["axis"], bone["order"] = np.array(w[1:4], dtype=float), w[4]
        elif w[0] == "dof":
            bone["dof"] = [d.lower() for d in w[1:]]
    children = {}
    for w in sections["hierarchy"]:
        if w[0] not in ("begin", "end"):
            children[w[0]] = w[1:]
    return {
        "metres": 0.0254 / length,
        "degrees": degrees,
        "root_order": [d.lower() for d in root["order"]],
        "bones": bones,
        "children": children,
    }


def parse_amc(text):
    frames = []
    for line in text.splitlines():
        w = line.split()
        if not w or w[0].startswith(("#", ":")):
            continue
        if len(w) == 1 and w[0].isdigit():
            frames.append({})
        else:
            frames[-1][w[0]] = [float(v) for v in w[1:]]
    return frames


def euler(angles_by_axis, order):
    """Rotation about static axes in `order` (first letter applied first): 'XYZ' -> Rz @ Ry @ Rx."""
    m = np.eye(3)
    for a in order:
        m = rot("xyz".index(a.lower()), angles_by_axis["xyz".index(a.lower())]) @ m
    return m


def amc_bone_starts(asf, frame):
    """Acclaim FK: L = L_parent C M C^-1, end = start + L (direction * length); returns where each bone
    starts (its parent's end; the root position for bones hanging off the root), in metres."""
    root = frame["root"]
    conv = 1.0 if asf["degrees"] else 180.0 / np.pi
    position = np.array([root[asf["root_order"].index(a)] for a in ("tx", "ty", "tz")])
    rot_dofs = [d for d in asf["root_order"] if d.startswith("r")]
    angles = np.zeros(3)
    for d in rot_dofs:
        angles["xyz".index(d[1])] = root[asf["root_order"].index(d)] * conv
    root_l = euler(angles, "".join(d[1] for d in rot_dofs))
    starts = {"root": position}
    todo = [(c, "root", root_l, position) for c in asf["children"].get("root", [])]
    while todo:
        name, _, parent_l, start = todo.pop()
        bone = asf["bones"][name]
        c = euler(bone["axis"] * conv, bone["order"])
        m = np.eye(3)
        for d, v in zip(bone["dof"], frame.get(name, [])):
            if d.startswith("r"):
                m = rot("xyz".index(d[1]), v * conv) @ m
        lb = parent_l @ c @ m @ c.T
        starts[name] = start
        end = start + lb @ (bone["direction"] * bone["length"])
        todo.extend((k, name, lb, end) for k in asf["children"].get(name, []))
    return {k: v * asf["metres"] for k, v in starts.items()}


@pytest.mark.parametrize("clip", ["HDM_bd_squat1Reps_001_120", "HDM_tr_lieDownFloor_019_120"])
def test_hdm05_amc_world_positions(clip):
    amc = DATA / "hdm05" / f"{clip}.amc"
    asf = parse_asf((DATA / "hdm05" / f"{clip[:6]}.asf").read_text(encoding="latin-1"))
    motion = parse_amc(amc.read_text(encoding="latin-1"))
    frames = [0, 10, 50, len(motion) - 1]
    got = scenewalk_fk(amc, frames)
    assert got["fps"] == 120.0
    assert len(got["joints"]) == 1 + len(asf["bones"])
    for f in frames:
        ours = amc_bone_starts(asf, motion[f])
        theirs = dict(zip(got["joints"], got["frames"][str(f)]))
        assert set(ours) == set(theirs)
        worst = max(np.abs(ours[k] - np.array(theirs[k])).max() for k in ours)
        assert worst < TOL_M, f"frame {f}: {worst} m"
