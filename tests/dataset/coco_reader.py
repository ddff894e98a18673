#!/usr/bin/env python3
"""Checks an lfsim `--format coco` dataset for what COCO's readers need of it.

`fields` (standard library only): the fields pycocotools' COCO index, loadRes and
COCOeval(..., 'keypoints') read, and those torchvision's CocoDetection and its detection
reference (coco_utils.ConvertCocoPolysToMask) read, with the values they must have:
  images: id, file_name, width, height;
  annotations: id, image_id, category_id, iscrowd, bbox [x, y, w, h], area,
    segmentation (a list of polygons [x1, y1, x2, y2, ...], at least 3 points each),
    keypoints (3 x the category's keypoints), num_keypoints (points with v > 0);
  categories: id, name, keypoints, skeleton, and lfsim's kpt_oks_sigmas, one per keypoint.
Also: area is the polygon's area, bbox its extent, the polygon inside the image, and the
OKS formula of COCOeval.computeOks (d^2 / (2 area (2 sigma)^2)) with these sigmas scores
exp(-1/4) for every point off by sqrt(2) sigma sqrt(area), as docs/datasets.md says.

`pycocotools`: COCO(gt), loadRes(detections equal to the ground truth), COCOeval with the
sigmas set by the three documented lines; AP must be 1. Exit 77 (skipped) when
pycocotools is not installed (Debian bookworm has no package of it).

`fields` also checks every annotation's keypoints against the sample's JSON labels
(x = u + 0.5, v as the labels' occlusion flags say). With KIND apriltag or aruco the
dataset is made of the scene with leader.identifier.kind=KIND: one category of that name,
5 keypoints (the black square's corners as printed, then its centre).

usage: coco_reader.py fields|pycocotools LFSIM SCENE WORKDIR [KIND]
"""
import json
import math
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from yolo_pose_reader import truth_points  # noqa: E402  (the same label-to-keypoint map)


def make_dataset(lfsim, scene, work, kind):
    out = os.path.join(work, "coco" if kind == "checker" else "coco-" + kind)
    shutil.rmtree(out, ignore_errors=True)
    extra = [] if kind == "checker" else ["--set", "leader.identifier.kind=" + kind]
    size = ["camera.width=160", "camera.height=120"] if kind == "checker" else ["camera.width=320", "camera.height=240"]
    subprocess.run([lfsim, "dataset", scene, "--count", "16", "--out", out, "--format", "coco", "--jobs", "2",
                    "--quiet", "--set", size[0], "--set", size[1]] + extra, check=True)
    return out


def check_against_labels(out, coco, kind):
    """Every annotation's keypoints are the labels' points in COCO's convention."""
    files = {im["id"]: im["file_name"] for im in coco["images"]}
    for a in coco["annotations"]:
        stem = os.path.splitext(files[a["image_id"]])[0]
        with open(os.path.join(out, "labels", stem + ".json")) as f:
            truth = json.load(f)["identifier"]
        kp = a["keypoints"]
        for i, (u, v, occluded) in enumerate(truth_points(truth, kind)):
            x, y, vis = kp[3 * i:3 * i + 3]
            if vis == 0:
                if (x, y) != (0, 0):
                    fail("annotation %r: keypoint %d v = 0 not at 0, 0" % (a["id"], i))
                continue
            if abs(x - (u + 0.5)) > 1e-9 or abs(y - (v + 0.5)) > 1e-9 or vis != (1 if occluded else 2):
                fail("annotation %r: keypoint %d %r, labels (%r, %r, occluded %r)" % (a["id"], i, kp[3 * i:3 * i + 3],
                                                                                     u, v, occluded))


def shoelace(poly):
    n = len(poly) // 2
    s = 0.0
    for i in range(n):
        x0, y0 = poly[2 * i], poly[2 * i + 1]
        x1, y1 = poly[2 * ((i + 1) % n)], poly[2 * ((i + 1) % n) + 1]
        s += x0 * y1 - x1 * y0
    return abs(s) / 2.0


def oks(gt, dt_keypoints, sigmas):
    """COCOeval.computeOks for one pair, gt with labelled points."""
    g = gt["keypoints"]
    total, n = 0.0, 0
    for k, sigma in enumerate(sigmas):
        if g[3 * k + 2] == 0:
            continue
        dx = dt_keypoints[3 * k] - g[3 * k]
        dy = dt_keypoints[3 * k + 1] - g[3 * k + 1]
        e = (dx * dx + dy * dy) / (2 * sigma) ** 2 / (gt["area"] + sys.float_info.epsilon) / 2
        total += math.exp(-e)
        n += 1
    return total / n


def check_fields(coco, kind):
    for key in ("images", "annotations", "categories"):
        if not isinstance(coco.get(key), list):
            fail(key + " missing")
    images = {}
    for im in coco["images"]:
        for key in ("id", "file_name", "width", "height"):
            if key not in im:
                fail("image without " + key)
        images[im["id"]] = im
    (cat,) = coco["categories"]
    k = len(cat["keypoints"])
    sigmas = cat.get("kpt_oks_sigmas")
    if not isinstance(sigmas, list) or len(sigmas) != k or min(sigmas) <= 0:
        fail("kpt_oks_sigmas %r: need one positive sigma per keypoint (%d)" % (sigmas, k))
    want = ("identifier", 9) if kind == "checker" else (kind, 5)
    if (cat["name"], k) != want:
        fail("category %r with %d keypoints, expected %r" % (cat["name"], k, want))
    if kind == "checker" and "centre" in cat["keypoints"]:
        fail("the centre is g11; a keypoint of its own would count twice in OKS")
    for a in coco["annotations"]:
        where = "annotation %r" % a.get("id")
        for key in ("id", "image_id", "category_id", "iscrowd", "bbox", "area", "segmentation", "keypoints",
                    "num_keypoints"):
            if key not in a:
                fail(where + ": " + key + " missing")
        im = images[a["image_id"]]
        if a["category_id"] != cat["id"] or a["iscrowd"] != 0:
            fail(where + ": category or iscrowd")
        if len(a["keypoints"]) != 3 * k:
            fail(where + ": %d keypoint numbers for %d keypoints" % (len(a["keypoints"]), k))
        v = a["keypoints"][2::3]
        if a["num_keypoints"] != sum(1 for x in v if x > 0) or any(x not in (0, 1, 2) for x in v):
            fail(where + ": num_keypoints or visibility")
        if len(a["segmentation"]) != 1:
            fail(where + ": one polygon expected")
        poly = a["segmentation"][0]
        if len(poly) < 6 or len(poly) % 2:
            fail(where + ": a polygon needs at least 3 points")
        xs, ys = poly[0::2], poly[1::2]
        if min(xs) < 0 or min(ys) < 0 or max(xs) > im["width"] or max(ys) > im["height"]:
            fail(where + ": polygon outside the image")
        if abs(shoelace(poly) - a["area"]) > 1e-6 * max(1.0, a["area"]):
            fail(where + ": area %r, polygon's %r" % (a["area"], shoelace(poly)))
        extent = [min(xs), min(ys), max(xs) - min(xs), max(ys) - min(ys)]
        if any(abs(p - q) > 1e-9 for p, q in zip(extent, a["bbox"])):
            fail(where + ": bbox %r, polygon's extent %r" % (a["bbox"], extent))
        if oks(a, a["keypoints"], sigmas) != 1.0:
            fail(where + ": OKS of the ground truth with itself")
        s = math.sqrt(a["area"])
        moved = list(a["keypoints"])
        for j, sigma in enumerate(sigmas):
            moved[3 * j] += math.sqrt(2.0) * sigma * s
        if abs(oks(a, moved, sigmas) - math.exp(-0.25)) > 1e-9:
            fail(where + ": OKS %r for points off by sqrt(2) sigma s" % oks(a, moved, sigmas))
    if not coco["annotations"]:
        fail("no annotation")
    print("coco fields: %d images, %d annotations, %d keypoints with sigmas" %
          (len(images), len(coco["annotations"]), k))


def check_pycocotools(path, coco):
    try:
        import numpy as np
        from pycocotools.coco import COCO
        from pycocotools.cocoeval import COCOeval
    except ImportError as e:
        print("SKIP: pycocotools not importable (%s); Debian bookworm has no package of it" % e)
        sys.exit(77)
    gt = COCO(path)
    cat = coco["categories"][0]["id"]
    dt = gt.loadRes([{"image_id": a["image_id"], "category_id": cat, "keypoints": a["keypoints"], "score": 1.0}
                     for a in coco["annotations"]])
    # The three lines of docs/datasets.md:
    E = COCOeval(gt, dt, "keypoints")
    E.params.kpt_oks_sigmas = np.array(gt.loadCats(cat)[0]["kpt_oks_sigmas"])
    E.evaluate(); E.accumulate(); E.summarize()
    if abs(E.stats[0] - 1.0) > 1e-9:
        fail("AP %r for detections equal to the ground truth" % E.stats[0])
    print("pycocotools: COCOeval keypoints AP = 1 for the ground truth")


def main():
    mode, lfsim, scene, work = sys.argv[1:5]
    kind = sys.argv[5] if len(sys.argv) > 5 else "checker"
    out = make_dataset(lfsim, scene, os.path.join(work, mode), kind)
    path = os.path.join(out, "annotations.json")
    with open(path) as f:
        coco = json.load(f)
    if mode == "fields":
        check_fields(coco, kind)
        check_against_labels(out, coco, kind)
    elif mode == "pycocotools":
        check_pycocotools(path, coco)
    else:
        fail("unknown mode " + mode)


if __name__ == "__main__":
    main()
