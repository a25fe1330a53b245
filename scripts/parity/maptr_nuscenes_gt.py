#!/usr/bin/env python3
"""MapTR's own nuScenes GT extraction against this project's GT cache, per class (docs/gt_pipeline.md).

Runs hustvl/MapTR's VectorizedLocalMap (projects/mmdet3d_plugin/datasets/nuscenes_map_dataset.py)
through nutonomy/nuscenes-devkit's map API (python-sdk/nuscenes/map_expansion) on a copy in
nuScenes format, for every sample of one split, and compares its instances with the patch elements
of the project's GT cache (flexmap_prepare) of the same split.

Both repositories are read from checkouts given on the command line; their code runs as written.
Stand-ins replace what the extraction does not use and Debian lacks: pyquaternion (a small
quaternion class), descartes, cv2, the devkit's NuScenes class and view_points; quaternion_yaw is
the devkit's definition (the rotated +x axis). Needs python3-shapely, numpy, matplotlib, PIL, tqdm
and torch (Debian: python3-torch).

Frames: MapTR's instances are in its LiDAR axes around lidar2global; the project's frame
(geometry/patch_frame.h) maps a MapTR point (x, y) to (y, -x). Sample order: the split list's
scenes in order, each followed along `next` (the GT cache's order).

Matching, per sample and class: a MapTR instance and a project element match when their symmetric
Hausdorff distance (vertices to polylines) is under --tol (1e-6 m). A MapTR instance that matches
only once its zero-width artefacts are removed (fold-backs: a vertex where the line turns back
within 1 mm; rings narrower than 1 mm on average) is counted as an artefact match; a MapTR ring that
is nothing but an artefact as an artefact ring.

  python3 maptr_nuscenes_gt.py --maptr MAPTR --devkit DEVKIT/python-sdk --root COPY \
      --version v1.0-synthetic --split-file COPY/splits.json --split val --cache CACHE.bin [--json OUT]
"""
import argparse
import ast
import json
import math
import os
import struct
import sys
import tempfile
import types

import numpy as np

CLASSES = ["divider", "ped_crossing", "boundary"]
ZERO_WIDTH = 1e-3


# ---------------------------------------------------------------------------------------------
# Stand-ins
class Quaternion:
    """The part of pyquaternion's Quaternion the extraction uses: (w, x, y, z), matrix=, rotation_matrix, q."""

    def __init__(self, *args, matrix=None):
        if matrix is not None:
            self.q = self._from_matrix(np.asarray(matrix, dtype=float)[:3, :3])
        else:
            v = args[0] if len(args) == 1 else args
            if isinstance(v, Quaternion):
                v = v.q
            self.q = np.asarray(v, dtype=float).reshape(4)
        self.q = self.q / np.linalg.norm(self.q)

    @staticmethod
    def _from_matrix(m):
        t = np.trace(m)
        if t > 0:
            s = 0.5 / math.sqrt(t + 1.0)
            return np.array([0.25 / s, (m[2, 1] - m[1, 2]) * s, (m[0, 2] - m[2, 0]) * s, (m[1, 0] - m[0, 1]) * s])
        i = int(np.argmax(np.diag(m)))
        if i == 0:
            s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            return np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
        if i == 1:
            s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            return np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s])
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        return np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s])

    @property
    def rotation_matrix(self):
        w, x, y, z = self.q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])

    def rotate(self, v):
        return self.rotation_matrix @ np.asarray(v, dtype=float)


def quaternion_yaw(q):
    """The devkit's quaternion_yaw: the yaw of the rotated +x axis."""
    v = np.dot(q.rotation_matrix, np.array([1, 0, 0]))
    return np.arctan2(v[1], v[0])


def install_stand_ins(devkit):
    """A `nuscenes` package holding the devkit's map_expansion modules as they are, and stand-ins."""
    mods = {
        "pyquaternion": {"Quaternion": Quaternion},
        "descartes": {"PolygonPatch": lambda *a, **k: None},
        "cv2": {},
        "nuscenes.nuscenes": {"NuScenes": object},
        "nuscenes.utils": {},
        "nuscenes.utils.geometry_utils": {"view_points": lambda *a, **k: None},
        "nuscenes.eval": {},
        "nuscenes.eval.common": {},
        "nuscenes.eval.common.utils": {"quaternion_yaw": quaternion_yaw, "Quaternion": Quaternion},
    }
    for name, attrs in mods.items():
        if name in sys.modules:
            continue
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        m.__path__ = []
        sys.modules[name] = m
    pkg = types.ModuleType("nuscenes")
    pkg.__path__ = [os.path.join(devkit, "nuscenes")]
    sys.modules["nuscenes"] = pkg
    import matplotlib
    matplotlib.use("Agg")
    import nuscenes.map_expansion.map_api as map_api  # the devkit's own file
    return map_api


def maptr_classes(maptr):
    """VectorizedLocalMap and LiDARInstanceLines from MapTR's file, executed as written."""
    path = os.path.join(maptr, "projects/mmdet3d_plugin/datasets/nuscenes_map_dataset.py")
    tree = ast.parse(open(path).read())
    keep = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name in ("VectorizedLocalMap", "LiDARInstanceLines")]
    if len(keep) != 2:
        sys.exit(f"{path}: VectorizedLocalMap / LiDARInstanceLines not found")
    import torch
    from shapely import affinity, ops
    from shapely.geometry import LineString, MultiLineString, MultiPolygon, Polygon, box
    from nuscenes.map_expansion.map_api import NuScenesMap, NuScenesMapExplorer
    ns = dict(np=np, torch=torch, ops=ops, affinity=affinity, box=box, LineString=LineString,
              MultiLineString=MultiLineString, MultiPolygon=MultiPolygon, Polygon=Polygon, Quaternion=Quaternion,
              quaternion_yaw=quaternion_yaw, NuScenesMap=NuScenesMap, NuScenesMapExplorer=NuScenesMapExplorer)
    exec(compile(ast.Module(body=keep, type_ignores=[]), path, "exec"), ns)
    return ns["VectorizedLocalMap"]


# ---------------------------------------------------------------------------------------------
# The copy's samples, in the GT cache's order
def load_table(root, version, name):
    with open(os.path.join(root, version, name + ".json")) as f:
        return json.load(f)


def split_samples(root, version, split_file, split):
    scenes = {s["name"]: s for s in load_table(root, version, "scene")}
    samples = {s["token"]: s for s in load_table(root, version, "sample")}
    logs = {l["token"]: l for l in load_table(root, version, "log")}
    calib = {c["token"]: c for c in load_table(root, version, "calibrated_sensor")}
    sensors = {s["token"]: s for s in load_table(root, version, "sensor")}
    poses = {p["token"]: p for p in load_table(root, version, "ego_pose")}
    lidar_sd = {}
    for sd in load_table(root, version, "sample_data"):
        if not sd["is_key_frame"]:
            continue
        if sensors[calib[sd["calibrated_sensor_token"]]["sensor_token"]]["channel"] == "LIDAR_TOP":
            lidar_sd[sd["sample_token"]] = sd
    with open(split_file) as f:
        names = json.load(f)[split]
    out = []
    for name in names:
        scene = scenes[name]
        location = logs[scene["log_token"]]["location"]
        token = scene["first_sample_token"]
        while token:
            sd = lidar_sd[token]
            cs, pose = calib[sd["calibrated_sensor_token"]], poses[sd["ego_pose_token"]]
            out.append(dict(token=token, location=location, cs=cs, pose=pose))
            token = samples[token]["next"]
    return out


def lidar2global(cs, pose):
    """As MapTR's vectormap_pipeline: ego2global @ lidar2ego -> translation, quaternion."""
    lidar2ego = np.eye(4)
    lidar2ego[:3, :3] = Quaternion(cs["rotation"]).rotation_matrix
    lidar2ego[:3, 3] = cs["translation"]
    ego2global = np.eye(4)
    ego2global[:3, :3] = Quaternion(pose["rotation"]).rotation_matrix
    ego2global[:3, 3] = pose["translation"]
    m = ego2global @ lidar2ego
    return list(m[:3, 3]), list(Quaternion(matrix=m).q)


# ---------------------------------------------------------------------------------------------
# The project's GT cache (flexmap/data/gt_cache.h)
def read_gt_cache(path):
    data = open(path, "rb").read()
    if data[:8] != b"FMGTCACH":
        sys.exit(f"{path}: not a GT cache")
    _version, _settings, _dataset, samples, elements, points = struct.unpack_from("<IQQQQQ", data, 8)
    off = 8 + struct.calcsize("<IQQQQQ")
    begin = struct.unpack_from(f"<{samples + 1}Q", data, off)
    off += 8 * (samples + 1)
    els = []
    for _ in range(elements):
        cls, area, _source, first, count = struct.unpack_from("<BBiQQ", data, off)
        off += struct.calcsize("<BBiQQ")
        els.append((cls, area, first, count))
    xy = np.frombuffer(data, dtype="<f8", count=2 * points, offset=off).reshape(-1, 2)
    out = []
    for s in range(samples):
        out.append([(CLASSES[c], xy[f:f + n].copy(), bool(a)) for c, a, f, n in els[begin[s]:begin[s + 1]]])
    return out


# ---------------------------------------------------------------------------------------------
# Geometry of the comparison
def point_to_polyline(p, line):
    a, b = line[:-1], line[1:]
    d = b - a
    ll = np.maximum((d * d).sum(1), 1e-300)
    t = np.clip(((p - a) * d).sum(1) / ll, 0, 1)
    return float(np.sqrt((((a + t[:, None] * d) - p) ** 2).sum(1)).min()) if len(line) > 1 else float(np.linalg.norm(p - line[0]))


def hausdorff(a, b):
    return max(max(point_to_polyline(p, b) for p in a), max(point_to_polyline(p, a) for p in b))


def folds_back(a, b, c, tol):
    u, v = b - a, c - b
    n = math.hypot(*u)
    return n > 0 and float(u @ v) < 0 and abs(u[0] * v[1] - u[1] * v[0]) / n <= tol


def remove_fold_backs(line, tol=ZERO_WIDTH):
    """Vertices where the line turns back within tol, and points within tol of the last kept one."""
    closed = len(line) >= 4 and np.array_equal(line[0], line[-1])
    pts = list(line[:-1] if closed else line)
    out = []
    for p in pts:
        dup = bool(out) and math.hypot(*(p - out[-1])) <= tol
        while not dup and len(out) >= 2 and folds_back(out[-2], out[-1], p, tol):
            out.pop()
            dup = math.hypot(*(p - out[-1])) <= tol
        if not dup:
            out.append(p)
    if closed:
        changed = True
        while changed and len(out) >= 3:
            changed = False
            if math.hypot(*(out[-1] - out[0])) <= tol or folds_back(out[-2], out[-1], out[0], tol):
                out.pop()
                changed = True
            elif folds_back(out[-1], out[0], out[1], tol):
                out.pop(0)
                changed = True
        if out:
            out.append(out[0])
    return np.array(out)


def zero_width_ring(ring, tol=ZERO_WIDTH):
    if len(ring) < 4:
        return True
    x, y = ring[:, 0], ring[:, 1]
    area = 0.5 * abs(float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1])))
    perimeter = float(np.sqrt((np.diff(ring, axis=0) ** 2).sum(1)).sum())
    return perimeter == 0 or 2 * area < tol * perimeter


def to_global(xy, centre, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([centre[0] + c * xy[:, 0] - s * xy[:, 1], centre[1] + s * xy[:, 0] + c * xy[:, 1]], 1)


def compare(maptr, ours, tol):
    """Counts for one sample and class: greedy one-to-one matching by Hausdorff distance."""
    r = dict(maptr=len(maptr), ours=len(ours), exact=0, artefact_match=0, artefact_ring=0, maptr_only=0, ours_only=0,
             worst=0.0)
    free = list(range(len(ours)))

    def nearest(line):
        return min(((hausdorff(line, ours[j]), j) for j in free), default=(math.inf, -1))

    for m in maptr:
        best, best_j = nearest(m)
        if best <= tol:
            r["exact"] += 1
            r["worst"] = max(r["worst"], best)
            free.remove(best_j)
            continue
        closed = len(m) >= 4 and np.array_equal(m[0], m[-1])
        clean = remove_fold_backs(m)
        if (closed and (len(clean) < 4 or zero_width_ring(clean))) or len(clean) < 2:
            r["artefact_ring"] += 1
            continue
        best, best_j = nearest(clean)
        if best <= tol:
            r["artefact_match"] += 1
            free.remove(best_j)
        else:
            r["maptr_only"] += 1
    r["ours_only"] = len(free)
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--maptr", required=True, help="hustvl/MapTR checkout")
    ap.add_argument("--devkit", required=True, help="nuscenes-devkit's python-sdk folder")
    ap.add_argument("--root", required=True)
    ap.add_argument("--version", default="v1.0-synthetic")
    ap.add_argument("--split-file", required=True)
    ap.add_argument("--split", default="val")
    ap.add_argument("--cache", required=True, help="the project's GT cache of the split")
    ap.add_argument("--patch", type=float, default=120.0)
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--json", help="write the counts here")
    ap.add_argument("--reference", choices=["maptr", "vehicle"], default="maptr",
                    help="the project's sample frame: maptr (lidar2global, patch_frame.h) or vehicle (the ego "
                         "pose's yaw around the ground point under the LiDAR, before MapTR's frame was adopted); "
                         "with vehicle both sides are compared in the global frame")
    a = ap.parse_args()

    map_api = install_stand_ins(a.devkit)
    VectorizedLocalMap = maptr_classes(a.maptr)
    samples = split_samples(a.root, a.version, a.split_file, a.split)
    cache = read_gt_cache(a.cache)
    if len(cache) != len(samples):
        sys.exit(f"{a.cache}: {len(cache)} samples, the split has {len(samples)}")
    locations = sorted({s["location"] for s in samples})
    map_api.locations.extend(l for l in locations if l not in map_api.locations)
    # MapTR's constructor loads its four official maps; the same attributes for the copy's maps.
    vm = VectorizedLocalMap.__new__(VectorizedLocalMap)
    vm.data_root = a.root
    vm.vec_classes = ["divider", "ped_crossing", "boundary"]
    vm.line_classes = ["road_divider", "lane_divider"]
    vm.ped_crossing_classes = ["ped_crossing"]
    vm.polygon_classes = ["road_segment", "lane"]
    vm.nusc_maps = {l: map_api.NuScenesMap(dataroot=a.root, map_name=l) for l in locations}
    vm.map_explorer = {l: map_api.NuScenesMapExplorer(vm.nusc_maps[l]) for l in locations}
    vm.patch_size = (a.patch, a.patch)
    vm.sample_dist, vm.num_samples, vm.padding, vm.fixed_num, vm.padding_value = 1, 250, False, -1, -10000

    totals = {c: dict(maptr=0, ours=0, exact=0, artefact_match=0, artefact_ring=0, maptr_only=0, ours_only=0, worst=0.0)
              for c in CLASSES}
    for i, s in enumerate(samples):
        t, q = lidar2global(s["cs"], s["pose"])
        res = vm.gen_vectorized_samples(s["location"], t, q)
        theirs = {c: [] for c in CLASSES}
        for inst, label in zip(res["gt_vecs_pts_loc"].instance_list, res["gt_vecs_label"]):
            xy = np.array(inst.coords)[:, :2]
            if a.reference == "maptr":
                theirs[CLASSES[label]].append(np.stack([xy[:, 1], -xy[:, 0]], 1))  # MapTR's LiDAR axes -> ours
            else:
                theirs[CLASSES[label]].append(to_global(xy, t[:2], quaternion_yaw(Quaternion(q))))
        if a.reference == "maptr":
            mine = {c: [xy for cls, xy, _ in cache[i] if cls == c] for c in CLASSES}
        else:
            ego = Quaternion(s["pose"]["rotation"]).rotation_matrix
            ground = np.asarray(s["pose"]["translation"]) + ego @ np.array([s["cs"]["translation"][0], s["cs"]["translation"][1], 0])
            yaw = math.atan2(ego[1, 0], ego[0, 0])
            mine = {c: [to_global(xy, ground[:2], yaw) for cls, xy, _ in cache[i] if cls == c] for c in CLASSES}
        for c in CLASSES:
            r = compare(theirs[c], mine[c], a.tol)
            for k, v in r.items():
                totals[c][k] = max(totals[c][k], v) if k == "worst" else totals[c][k] + v
        if (i + 1) % 20 == 0:
            print(f"{i + 1}/{len(samples)} samples", file=sys.stderr)

    print(f"{len(samples)} samples of split {a.split}, {len(locations)} locations; match: Hausdorff <= {a.tol} m")
    print("| class | MapTR instances | project elements | identical | identical once MapTR's fold-backs are removed "
          "| MapTR zero-width rings | MapTR only | project only | worst identical (m) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for c in CLASSES:
        r = totals[c]
        print(f"| {c} | {r['maptr']} | {r['ours']} | {r['exact']} | {r['artefact_match']} | {r['artefact_ring']} "
              f"| {r['maptr_only']} | {r['ours_only']} | {r['worst']:.1e} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(samples=len(samples), tol=a.tol, classes=totals), f, indent=1)


if __name__ == "__main__":
    main()
