#!/usr/bin/env python3
"""The learned detector's smoke test (ctest `learned_detector_smoke`, label python;
docs/learned-detector.md): a few hundred low-resolution images from `lfsim dataset`, a tiny
model, a few epochs on one thread. Asserts that

1. the webdataset reader and the COCO reader give the same samples the same targets, and
   the heat-map grid's encoding of a target decodes back to it;
2. training lowers the loss: the last epoch's mean loss is below LOSS_RATIO times the
   first's, and the held-out loss is below its value before training;
3. the model beats a fixed guess (the image centre) on held-out images: its median centre
   error is below GUESS_MARGIN times the guess's, and it finds at least DETECTION_GAIN more
   of the positives within 3 px than the guess does, and it answers fewer of the negatives
   than the guess (which answers every image).

Exit 77 (ctest: skipped) when torch or numpy is missing.

    LFSIM_CLI=build/tools/lfsim LFSIM_SCENES_DIR=scenes PYTHONPATH=build/python \\
        /usr/bin/python3 tools/learned_detector/smoke_test.py
"""

import importlib.util
import os
import subprocess
import sys
import tempfile

missing = [m for m in ("numpy", "torch") if importlib.util.find_spec(m) is None]
if missing:
    print("learned_detector_smoke skipped: " + ", ".join(missing) + " not importable "
          "(Debian: python3-numpy python3-torch; ./setup.sh installs them)")
    sys.exit(77)

import torch  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import centre_net as cn  # noqa: E402

WIDTH, HEIGHT = 160, 120
TRAIN, HELD_OUT, WDS = 320, 80, 12
EPOCHS = 24
# Margins, each far from what the fixed guess can reach and well inside what the run gives
# (docs/learned-detector.md lists the measured values).
LOSS_RATIO = 0.2
GUESS_MARGIN = 0.15
DETECTION_GAIN = 0.5


def make(cli, scene, out, count, seed, fmt):
    args = [cli, "dataset", scene, "--count", str(count), "--seed", str(seed), "--format", fmt,
            "--jobs", "2", "--quiet", "--out", out,
            "--set", f"camera.width={WIDTH}", "--set", f"camera.height={HEIGHT}"]
    p = subprocess.run(args, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        sys.exit(f"learned_detector_smoke: {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    return ok


def main():
    cli = os.environ["LFSIM_CLI"]
    scene = os.path.join(os.environ["LFSIM_SCENES_DIR"], "default.yaml")
    torch.set_num_threads(1)  # two threads wait for each other on a loaded machine
    good = True
    with tempfile.TemporaryDirectory() as tmp:
        make(cli, scene, f"{tmp}/train", TRAIN, 1, "coco")
        make(cli, scene, f"{tmp}/held", HELD_OUT, 2, "coco")
        make(cli, scene, f"{tmp}/wds", WDS, 2, "webdataset")
        train = cn.CentreDataset.from_coco(f"{tmp}/train")
        held = cn.CentreDataset.from_coco(f"{tmp}/held")
        wds = cn.CentreDataset.from_webdataset(f"{tmp}/wds")

    same = len(wds) == WDS and torch.allclose(wds.targets, held.targets[:WDS], atol=1e-3) and all(
        torch.equal(a, b) for a, b in zip(wds.images, held.images[:WDS]))
    good &= check(same, f"webdataset and COCO readers agree on the first {WDS} samples of seed 2")

    # The grid's encoding inverts: a network output that puts all probability on the
    # target's cell with the target's offset decodes to the labelled centre (to float32).
    cls, _, off = cn._cells(held.targets, WIDTH // (cn.SCALE * cn.STRIDE), HEIGHT // (cn.SCALE * cn.STRIDE))
    gw, gh = WIDTH // (cn.SCALE * cn.STRIDE), HEIGHT // (cn.SCALE * cn.STRIDE)
    logits = torch.full((len(held), gw * gh + 1), -30.0)
    logits[torch.arange(len(held)), cls] = 30.0
    offsets = torch.zeros(len(held), 2, gh, gw)
    for i, c in enumerate(cls.tolist()):
        if c < gw * gh:
            offsets[i, :, c // gw, c % gw] = off[i]
    decoded = cn.decode((logits, offsets))
    err = max((abs(d[0] - t[1]) + abs(d[1] - t[2]) if d else (0.0 if t[0] < 0.5 else float("inf")))
              for d, t in zip(decoded, held.targets.tolist()))
    good &= check(err < 1e-3 and all((d is None) == (t < 0.5) for d, t in zip(decoded, held.targets[:, 0].tolist())),
                  f"the grid encoding decodes to the labels (largest error {err:.1e} px)")

    torch.manual_seed(0)
    model = cn.CentreNet(width=16)
    before = cn.mean_loss(model, held)
    history = cn.train(model, train, epochs=EPOCHS, batch_size=32, lr=4e-3, seed=0, log=print)
    after = cn.mean_loss(model, held)
    good &= check(history[-1] < LOSS_RATIO * history[0],
                  f"training loss {history[0]:.3f} -> {history[-1]:.3f} (< {LOSS_RATIO} x first)")
    good &= check(after < before, f"held-out loss {before:.3f} -> {after:.3f}")

    m = cn.score(cn.predict(model, held), held)
    g = cn.score(cn.fixed_guess(held, (WIDTH - 1) / 2, (HEIGHT - 1) / 2), held)
    print(f"held-out ({m['positives']} positives, {m['negatives']} negatives): model {m}")
    print(f"image-centre guess: {g}")
    good &= check(m["median_error_px"] < GUESS_MARGIN * g["median_error_px"],
                  f"median error {m['median_error_px']:.2f} px < {GUESS_MARGIN} x the guess's "
                  f"{g['median_error_px']:.2f} px")
    good &= check(m["detection_rate"] >= g["detection_rate"] + DETECTION_GAIN,
                  f"detection rate within 3 px {m['detection_rate']:.3f} >= guess "
                  f"{g['detection_rate']:.3f} + {DETECTION_GAIN}")
    good &= check(m["false_positives"] < g["false_positives"],
                  f"false positives {m['false_positives']} < the guess's {g['false_positives']} "
                  f"(of {g['negatives']} negatives)")
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
