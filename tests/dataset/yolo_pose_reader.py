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

usage: yolo_pose_reader.py LFSIM SCENE WORKDIR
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


def main():
    lfsim, scene, work = sys.argv[1:4]
    out = os.path.join(work, "yolo")
    shutil.rmtree(out, ignore_errors=True)
    count = 16
    subprocess.run([lfsim, "dataset", scene, "--count", str(count), "--out", out, "--format", "yolo",
                    "--jobs", "2", "--quiet", "--set", "camera.width=160", "--set", "camera.height=120"],
                   check=True)

    data = read_yaml_subset(os.path.join(out, "dataset.yaml"))
    for key in ("train", "val", "kpt_shape", "flip_idx", "names"):
        if key not in data:
            fail("dataset.yaml: %s missing" % key)
    root = data.get("path", out)
    k, dims = data["kpt_shape"]
    if (k, dims) != (9, 3):
        fail("kpt_shape %r, expected [9, 3]" % data["kpt_shape"])
    flip = data["flip_idx"]
    if sorted(flip) != list(range(k)) or any(flip[flip[i]] != i for i in range(k)):
        fail("flip_idx %r is not a permutation that undoes itself" % flip)
    if data["names"] != {0: "identifier"}:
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
            fail(text_path + ": expected one line of 5 + 3 x 9 fields")
        fields = lines[0]
        if fields[0] != "0":
            fail(text_path + ": class " + fields[0])
        values = [float(x) for x in fields[1:]]
        cx, cy, bw, bh = values[:4]
        for v in values:
            if not 0.0 <= v <= 1.0 and v not in (2.0,):
                fail("%s: value %r outside [0, 1]" % (text_path, v))
        for i in range(k):
            x, y, vis = values[4 + 3 * i:7 + 3 * i]
            if vis not in (0.0, 1.0, 2.0):
                fail("%s: visibility %r" % (text_path, vis))
            u, v = truth["grid_px"][i]
            inside = 0 <= u + 0.5 < w and 0 <= v + 0.5 < h
            if (vis > 0) != inside:
                fail("%s: keypoint %d visibility %r, label says inside=%r" % (text_path, i, vis, inside))
            occluded = truth.get("grid_occluded", [False] * k)[i]
            if inside and vis != (1.0 if occluded else 2.0):
                fail("%s: keypoint %d visibility %r, grid_occluded %r" % (text_path, i, vis, occluded))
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
        if abs(values[4 + 3 * 4] - (centre[0] + 0.5) / w) > tol:
            fail(text_path + ": keypoint g11 is not the labelled centre")
    if positives == 0:
        fail("no positive sample among %d" % count)
    print("yolo pose reader: %d images, %d positives, every label matches" % (count, positives))


if __name__ == "__main__":
    main()
