#!/usr/bin/env python3
"""Reads an lfsim `--format webdataset` dataset the way the webdataset library groups a
tar (members keyed by the name up to the first dot, a sample's members adjacent), with
the standard library only, and checks its labels against a `--format coco` dataset of the
same scene and seed: the same images, the same identifier labels, and the keypoints that
the labels give (the COCO annotation's) for each positive.

With KIND apriltag or aruco the scene is made with leader.identifier.kind=KIND, and every
label must carry identifier.tag with 4 corners and their occlusion flags.

usage: webdataset_reader.py LFSIM SCENE WORKDIR [KIND]
"""
import json
import os
import shutil
import subprocess
import sys
import tarfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from yolo_pose_reader import fail, truth_points  # noqa: E402


def make(lfsim, scene, out, fmt, kind):
    shutil.rmtree(out, ignore_errors=True)
    extra = [] if kind == "checker" else ["--set", "leader.identifier.kind=" + kind]
    layout = ["--shard-samples", "5"] if fmt == "webdataset" else []  # three tars
    subprocess.run([lfsim, "dataset", scene, "--count", "12", "--out", out, "--format", fmt, "--jobs", "2"] + layout + [
                    "--quiet", "--set", "camera.width=320", "--set", "camera.height=240"] + extra,
                   check=True)


def read_samples(out):
    """{key: {extension: bytes}} of every tar, checking that a sample's members are adjacent."""
    samples, order = {}, []
    for name in sorted(n for n in os.listdir(out) if n.endswith(".tar")):
        with tarfile.open(os.path.join(out, name)) as tar:
            previous = None
            for member in tar:
                key, _, ext = member.name.partition(".")
                if key != previous and key in samples:
                    fail("%s: members of sample %s not adjacent" % (name, key))
                samples.setdefault(key, {})[ext] = tar.extractfile(member).read()
                if key != previous:
                    order.append(key)
                previous = key
    if order != sorted(order):
        fail("samples out of order: %r" % order)
    return samples


def main():
    lfsim, scene, work = sys.argv[1:4]
    kind = sys.argv[4] if len(sys.argv) > 4 else "checker"
    wds, coco_dir = os.path.join(work, "wds-" + kind), os.path.join(work, "wds-coco-" + kind)
    make(lfsim, scene, wds, "webdataset", kind)
    make(lfsim, scene, coco_dir, "coco", kind)
    samples = read_samples(wds)
    with open(os.path.join(coco_dir, "annotations.json")) as f:
        coco = json.load(f)
    annotation = {a["image_id"]: a for a in coco["annotations"]}
    if len(samples) != 12:
        fail("%d samples in the tars, expected 12" % len(samples))
    positives = 0
    for key, members in samples.items():
        if set(members) != {"png", "json"}:
            fail("sample %s has members %r" % (key, sorted(members)))
        labels = json.loads(members["json"])
        with open(os.path.join(coco_dir, "images", key + ".png"), "rb") as f:
            if f.read() != members["png"]:
                fail("sample %s: image differs from the coco dataset's" % key)
        with open(os.path.join(coco_dir, "labels", key + ".json")) as f:
            other = json.load(f)
        if labels["identifier"] != other["identifier"]:
            fail("sample %s: identifier labels differ from the coco dataset's" % key)
        truth = labels["identifier"]
        if kind != "checker":
            tag = truth.get("tag")
            if tag is None or tag["kind"] != kind:
                fail("sample %s: no identifier.tag of kind %s" % (key, kind))
            if tag["corners_px"] is not None and len(tag["corners_px"]) != 4:
                fail("sample %s: corners_px %r" % (key, tag["corners_px"]))
        a = annotation.get(labels["index"])
        if a is None:
            continue
        positives += 1
        for i, (u, v, occluded) in enumerate(truth_points(truth, kind)):
            x, y, vis = a["keypoints"][3 * i:3 * i + 3]
            if vis and (abs(x - (u + 0.5)) > 1e-9 or abs(y - (v + 0.5)) > 1e-9 or vis != (1 if occluded else 2)):
                fail("sample %s: keypoint %d of the annotation %r, labels %r" % (key, i, (x, y, vis), (u, v, occluded)))
    if positives == 0:
        fail("no positive sample")
    print("webdataset reader (%s): %d samples, %d positives, labels and keypoints match" % (kind, len(samples), positives))


if __name__ == "__main__":
    main()
