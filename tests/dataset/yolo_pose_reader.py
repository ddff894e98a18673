#!/usr/bin/env python3
"""Reads an lfsim `--format yolo` dataset the way the Ultralytics pose format is documented
(https://docs.ultralytics.com/datasets/pose/), with the standard library only, and checks
it against lfsim's own JSON labels.

The documented format, which this reader implements and nothing more:
- a dataset YAML with `train` and `val` (image folders, relative to `path`, or to the
  YAML's folder when `path` is absent), `kpt_shape: [K, 3]`, `flip_idx` (K indices) and
  `names` (class index -> name);
- per image, a label file found by replacing the last `images` folder of its path with
  `labels` and its extension with `.txt`; one line per object:
  `class cx cy w h x1 y1 v1 ... xK yK vK`, every coordinate divided by the image's width
  or height (so in [0, 1]), v 0 = not labelled, 1 = labelled but not visible, 2 = visible;
  an empty file is an image with no object.

A tag dataset (KIND apriltag or aruco: the scene with leader.identifier.kind=KIND) has 5
keypoints, the black square's corners as printed (top-left, top-right, bottom-right,
bottom-left) and the centre, checked against the labels' identifier.tag.corners_px, which
hold each library's own corner order (docs/fiducials.md, "Labels").

usage: yolo_pose_reader.py LFSIM SCENE WORKDIR [KIND]
"""
import json
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def parse_scalar(text):
    text = text.strip()
    if text.startswith("[") and text.endswith("]"):
        return [parse_scalar(t) for t in text[1:-1].split(",") if t.strip()]
    try:
        return int(text)
    except ValueError:
        return text


def read_yaml_subset(path):
    """The YAML the format uses: `key: value`, `key: [a, b]`, and one nested map
    (`names:` then indented `0: name`). Anything else is refused, so that a writer that
    strays from the documented shape fails here rather than being half understood."""
    data, current = {}, None
    with open(path) as f:
        for n, raw in enumerate(f, 1):
            line = raw.split("#", 1)[0].rstrip()
            if not line:
                continue
            if line.startswith("  ") and current is not None:
                key, sep, value = line.strip().partition(":")
                if not sep:
                    fail("%s:%d: expected 'key: value' in %s" % (path, n, current))
                data[current][parse_scalar(key)] = parse_scalar(value)
                continue
            key, sep, value = line.partition(":")
            if not sep or line.startswith(" "):
                fail("%s:%d: not in the documented YAML shape: %r" % (path, n, raw))
            if value.strip():
                data[key.strip()] = parse_scalar(value)
                current = None
            else:
                data[key.strip()] = {}
                current = key.strip()
    return data


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n":
        fail(path + ": not a PNG")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def label_path(image_path):
    head, images, tail = image_path.rpartition(os.sep + "images" + os.sep)
    if not images:
        fail(image_path + ": no images folder in the path")
    return head + os.sep + "labels" + os.sep + os.path.splitext(tail)[0] + ".txt"


# Where keypoint k of a tag (top-left, top-right, bottom-right, bottom-left as printed) is
# in corners_px: apriltag lists bottom-left, bottom-right, top-right, top-left; aruco
# top-left, top-right, bottom-right, bottom-left.
TAG_CORNER_INDEX = {"apriltag": [3, 2, 1, 0], "aruco": [0, 1, 2, 3]}


def truth_points(truth, kind):
    """(u, v, occluded) per keypoint from the JSON labels' identifier object."""
    occluded = truth.get("grid_occluded", [False] * 9)
    if kind == "checker":
        return [(p[0], p[1], occluded[i]) for i, p in enumerate(truth["grid_px"])]
    tag = truth["tag"]
    if tag["kind"] != kind:
        fail("labels show a %s, expected %s" % (tag["kind"], kind))
    hidden = tag.get("corners_occluded", [False] * 4)
    points = [(tag["corners_px"][i][0], tag["corners_px"][i][1], hidden[i]) for i in TAG_CORNER_INDEX[kind]]
    # The tag's centre is the grid's centre g11, tested for occlusion as such.
    return points + [(truth["centre_px"][0], truth["centre_px"][1], occluded[4])]


def main():
    lfsim, scene, work = sys.argv[1:4]
    kind = sys.argv[4] if len(sys.argv) > 4 else "checker"
    out = os.path.join(work, "yolo" if kind == "checker" else "yolo-" + kind)
    shutil.rmtree(out, ignore_errors=True)
    count = 16
    extra = [] if kind == "checker" else ["--set", "leader.identifier.kind=" + kind]
    # A tag needs more pixels than the checker to show its corners: 320x240 for tags.
    size = ["camera.width=160", "camera.height=120"] if kind == "checker" else ["camera.width=320", "camera.height=240"]
    subprocess.run([lfsim, "dataset", scene, "--count", str(count), "--out", out, "--format", "yolo",
                    "--jobs", "2", "--quiet", "--set", size[0], "--set", size[1]] + extra,
                   check=True)
    want_k, want_name = (9, "identifier") if kind == "checker" else (5, kind)

    data = read_yaml_subset(os.path.join(out, "dataset.yaml"))
    for key in ("train", "val", "kpt_shape", "flip_idx", "names"):
        if key not in data:
            fail("dataset.yaml: %s missing" % key)
    root = data.get("path", out)
    k, dims = data["kpt_shape"]
    if (k, dims) != (want_k, 3):
        fail("kpt_shape %r, expected [%d, 3]" % (data["kpt_shape"], want_k))
    flip = data["flip_idx"]
    if sorted(flip) != list(range(k)) or any(flip[flip[i]] != i for i in range(k)):
        fail("flip_idx %r is not a permutation that undoes itself" % flip)
    if data["names"] != {0: want_name}:
        fail("names %r" % data["names"])

    images_dir = os.path.join(root, data["train"])
    images = sorted(os.path.join(images_dir, n) for n in os.listdir(images_dir))
    if len(images) != count:
        fail("%d images, expected %d" % (len(images), count))
    positives = 0
    tol = 1e-6  # the writer's 6 decimals, normalised
    for image in images:
        w, h = png_size(image)
        text_path = label_path(image)
        with open(text_path) as f:
            lines = [l.split() for l in f.read().splitlines()]
        with open(os.path.splitext(text_path)[0] + ".json") as f:
            truth = json.load(f)["identifier"]
        if not truth["visible"]:
            if lines:
                fail(text_path + ": a negative sample must have an empty label file")
            continue
        positives += 1
        if len(lines) != 1 or len(lines[0]) != 5 + 3 * k:
            fail(text_path + ": expected one line of 5 + 3 x %d fields" % k)
        fields = lines[0]
        if fields[0] != "0":
            fail(text_path + ": class " + fields[0])
        values = [float(x) for x in fields[1:]]
        cx, cy, bw, bh = values[:4]
        for v in values:
            if not 0.0 <= v <= 1.0 and v not in (2.0,):
                fail("%s: value %r outside [0, 1]" % (text_path, v))
        points = truth_points(truth, kind)
        for i in range(k):
            x, y, vis = values[4 + 3 * i:7 + 3 * i]
            if vis not in (0.0, 1.0, 2.0):
                fail("%s: visibility %r" % (text_path, vis))
            u, v, occluded = points[i]
            inside = 0 <= u + 0.5 < w and 0 <= v + 0.5 < h
            if (vis > 0) != inside:
                fail("%s: keypoint %d visibility %r, label says inside=%r" % (text_path, i, vis, inside))
            if inside and vis != (1.0 if occluded else 2.0):
                fail("%s: keypoint %d visibility %r, occluded %r" % (text_path, i, vis, occluded))
            if not inside:
                if (x, y) != (0.0, 0.0):
                    fail("%s: unlabelled keypoint %d not at 0, 0" % (text_path, i))
                continue
            # Normalised from the image's top-left corner: (u + 0.5) / w.
            if abs(x - (u + 0.5) / w) > tol or abs(y - (v + 0.5) / h) > tol:
                fail("%s: keypoint %d at %r, %r; label %r, %r" % (text_path, i, x, y, u, v))
            # A box edge and a point on it (a plate without frame) are each rounded: 3 roundings.
            box_tol = 3 * tol
            if not (cx - bw / 2 - box_tol <= x <= cx + bw / 2 + box_tol and
                    cy - bh / 2 - box_tol <= y <= cy + bh / 2 + box_tol):
                fail("%s: keypoint %d outside its box" % (text_path, i))
        centre = truth["centre_px"]
        centre_k = 4  # g11, or the tag's fifth keypoint
        if abs(values[4 + 3 * centre_k] - (centre[0] + 0.5) / w) > tol:
            fail(text_path + ": keypoint %d is not the labelled centre" % centre_k)
    if positives == 0:
        fail("no positive sample among %d" % count)
    print("yolo pose reader (%s): %d images, %d positives, every label matches" % (kind, count, positives))


if __name__ == "__main__":
    main()
