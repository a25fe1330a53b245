#!/usr/bin/env python3
"""A configuration's per-view AP computed by MapTR's own evaluation code, against this project's.

Runs hustvl/MapTR's map_utils (projects/mmdet3d_plugin/datasets/map_utils: mean_ap.py, tpfp.py,
tpfp_chamfer.py) as written on the ground truth and predictions that flexmap_eval wrote for one
camera configuration (<work dir>/<config>/ground_truth.json, predictions.json), one camera stream
at a time, with MapTR's nuScenes settings (eval_use_same_gt_sample_num_flag: predictions and GT
resampled to 100 points, Chamfer thresholds 0.5 / 1.0 / 1.5 m), and compares each AP with the
stream's in <config>/metrics.json (per_view). Stand-ins replace mmcv's Timer, dump and print_log,
terminaltables and mmdet's bbox_overlaps (not used with the Chamfer metric). Needs python3-shapely,
numpy and scipy.

  python3 maptr_ap.py --maptr MAPTR --config-dir WORK/eval/iter_N/all6 [--tol 1e-6]
"""
import argparse
import importlib.util
import json
import os
import pickle
import sys
import tempfile
import time
import types

import numpy as np


def install_stand_ins():
    class Timer:
        def __init__(self):
            self.start = self.last = time.time()

        def since_start(self):
            return time.time() - self.start

        def since_last_check(self):
            now, self.last = time.time(), time.time()
            return now - self.last

    def dump(obj, path):
        with open(path, "wb") as f:
            pickle.dump(obj, f)

    mmcv = types.ModuleType("mmcv")
    mmcv.Timer, mmcv.dump = Timer, dump
    mmcv.mkdir_or_exist = lambda d: os.makedirs(d, exist_ok=True)
    utils = types.ModuleType("mmcv.utils")
    utils.print_log = lambda msg, logger=None: None
    mmcv.utils = utils
    tables = types.ModuleType("terminaltables")

    class AsciiTable:
        def __init__(self, data):
            self.table = "\n".join(" | ".join(str(c) for c in row) for row in data)

    tables.AsciiTable = AsciiTable
    overlaps = types.ModuleType("mmdet.core.evaluation.bbox_overlaps")
    overlaps.bbox_overlaps = None
    for name, m in {"mmcv": mmcv, "mmcv.utils": utils, "terminaltables": tables, "mmdet": types.ModuleType("mmdet"),
                    "mmdet.core": types.ModuleType("mmdet.core"),
                    "mmdet.core.evaluation": types.ModuleType("mmdet.core.evaluation"),
                    "mmdet.core.evaluation.bbox_overlaps": overlaps}.items():
        sys.modules.setdefault(name, m)


def load_map_utils(maptr):
    """MapTR's map_utils files as the package `maptr_map_utils` (their relative imports resolve)."""
    folder = os.path.join(maptr, "projects/mmdet3d_plugin/datasets/map_utils")
    pkg = types.ModuleType("maptr_map_utils")
    pkg.__path__ = [folder]
    sys.modules["maptr_map_utils"] = pkg
    mods = {}
    for name in ("tpfp_chamfer", "tpfp", "mean_ap"):
        spec = importlib.util.spec_from_file_location(f"maptr_map_utils.{name}", os.path.join(folder, name + ".py"))
        m = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = m
        spec.loader.exec_module(m)
        mods[name] = m
    return mods["mean_ap"]


def frames_by_view(path):
    with open(path) as f:
        d = json.load(f)
    out = {}
    for fr in d["frames"]:
        out.setdefault(fr["view"], {})[fr["sample"]] = fr["elements"]
    return d["meta"]["classes"], out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--maptr", required=True, help="hustvl/MapTR checkout")
    ap.add_argument("--config-dir", required=True, help="flexmap_eval's folder of one configuration")
    ap.add_argument("--tol", type=float, default=1e-6, help="largest AP difference counted as agreeing")
    ap.add_argument("--nproc", type=int, default=2)
    a = ap.parse_args()
    install_stand_ins()
    mean_ap = load_map_utils(a.maptr)
    classes, gt = frames_by_view(os.path.join(a.config_dir, "ground_truth.json"))
    _, pred = frames_by_view(os.path.join(a.config_dir, "predictions.json"))
    with open(os.path.join(a.config_dir, "metrics.json")) as f:
        ours = json.load(f)["per_view"]
    thresholds = [0.5, 1.0, 1.5]
    rows, agree, cells, worst = [], 0, 0, 0.0
    tmp = tempfile.mkdtemp()
    for view in sorted(ours):
        samples = list(gt[view])
        annotations = [{"vectors": [{"pts": np.array(e["points"]), "type": e["class"]} for e in gt[view][s]]}
                       for s in samples]
        gens = [{"vectors": [{"pts": np.array(e["points"]), "type": e["class"], "confidence_level": e["score"]}
                             for e in pred[view].get(s, [])]} for s in samples]
        cls_gens, cls_gts = mean_ap.format_res_gt_by_classes(os.path.join(tmp, "results.json"), gens, annotations,
                                                            cls_names=classes, num_pred_pts_per_instance=20,
                                                            eval_use_same_gt_sample_num_flag=True, nproc=a.nproc)
        for thr in thresholds:
            _, results = mean_ap.eval_map(gens, annotations, cls_gens, cls_gts, threshold=thr, cls_names=classes,
                                          metric="chamfer", nproc=a.nproc)
            for c, r in zip(classes, results):
                theirs = float(r["ap"]) if r["num_gts"] > 0 else None
                mine = ours[view][c][f"{thr:.1f}"] if f"{thr:.1f}" in ours[view][c] else ours[view][c].get(str(thr))
                if theirs is None or mine is None:
                    continue
                d = abs(theirs - mine)
                cells += 1
                agree += d <= a.tol
                worst = max(worst, d)
                rows.append((view, c, thr, theirs, mine, d))
    print(f"{a.config_dir}: {agree} of {cells} (stream, class, threshold) cells agree to {a.tol}; largest difference {worst:.2e}")
    print("| stream | class | thr (m) | MapTR's code | flexmap_eval | difference |")
    print("| --- | --- | --- | --- | --- | --- |")
    for view, c, thr, t, m, d in rows:
        if d > a.tol:
            print(f"| {view} | {c} | {thr} | {t:.6f} | {m:.6f} | {d:.1e} |")


if __name__ == "__main__":
    main()
