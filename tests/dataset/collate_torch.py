#!/usr/bin/env python3
"""PyTorch's default batch collation on lfsim labels (docs/datasets.md, "Batches of labels").

Makes the same folder dataset twice, with identifiers behind the camera among its
samples (every negative out of view), without and with `--missing-points zeros`, and
collates the samples' `identifier` objects with torch.utils.data.default_collate: the
null points must fail it, the zeros must give tensors of one shape per key, with the
points behind the camera at v = 0. Exit 77 (skipped) without torch (Debian python3-torch).

usage: collate_torch.py LFSIM SCENE WORKDIR
"""
import glob
import json
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def make(lfsim, scene, out, extra):
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run([lfsim, "dataset", scene, "--count", "12", "--out", out, "--jobs", "2", "--quiet",
                    "--set", "camera.width=160", "--set", "camera.height=120",
                    "--set", "dataset.out_of_view_share=0.5", "--set", "dataset.occluded_share=0"] + extra,
                   check=True)
    labels = []
    for path in sorted(glob.glob(os.path.join(out, "labels", "*.json"))):
        with open(path) as f:
            labels.append(json.load(f)["identifier"])
    return labels


def main():
    try:
        import torch
        from torch.utils.data import default_collate
    except ImportError as e:
        print("SKIP: torch not importable (%s); Debian package python3-torch" % e)
        sys.exit(77)
    lfsim, scene, work = sys.argv[1:4]
    nulls = make(lfsim, scene, os.path.join(work, "collate-null"), [])
    behind = [i for i, l in enumerate(nulls) if l["grid_px"] is None]
    if not behind:
        fail("no identifier behind the camera among the samples: the test would prove nothing")
    try:
        default_collate(nulls)
        fail("default_collate accepted null points")
    except (TypeError, KeyError, RuntimeError) as e:
        print("null points: default_collate fails as documented: %s" % str(e).splitlines()[0])

    zeros = make(lfsim, scene, os.path.join(work, "collate-zeros"), ["--missing-points", "zeros"])
    batch = default_collate(zeros)
    n = len(zeros)
    grid = torch.stack([torch.stack(row, dim=-1) for row in batch["grid_px"]], dim=1)  # n x 9 x 2
    vis = torch.stack(batch["grid_visibility"], dim=1)  # n x 9
    if tuple(grid.shape) != (n, 9, 2) or tuple(vis.shape) != (n, 9):
        fail("shapes %s, %s" % (tuple(grid.shape), tuple(vis.shape)))
    for i in behind:
        if vis[i].any() or grid[i].abs().sum() != 0:
            fail("sample %d behind the camera: points %s, v %s" % (i, grid[i].tolist(), vis[i].tolist()))
    print("zeros: default_collate gives grid_px %s and grid_visibility %s; %d samples behind the camera at v = 0"
          % (tuple(grid.shape), tuple(vis.shape), len(behind)))


if __name__ == "__main__":
    main()
