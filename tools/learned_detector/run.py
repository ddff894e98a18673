#!/usr/bin/env python3
"""The learned detector, end to end (docs/learned-detector.md): generate datasets with the
lfsim CLI, train the heat-map CNN of centre_net.py on them, score it on held-out generated
images and on the photo corpus, then run it in the closed loop through `lfsim.run`'s
detector callback beside the shipped detectors.

    PYTHONPATH=build/python /usr/bin/python3 tools/learned_detector/run.py \\
        --cli build/tools/lfsim --out /tmp/learned

Writes OUT/report.json (every number below) and OUT/model.pt (the weights), and prints the
tables docs/learned-detector.md shows. Datasets already in OUT are reused (the CLI resumes a
complete dataset made with the same arguments).
"""

import argparse
import json
import os
import subprocess
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import centre_net as cn  # noqa: E402

import lfsim  # noqa: E402


def make(cli, scene, out, count, seed, width, height):
    args = [cli, "dataset", scene, "--count", str(count), "--seed", str(seed), "--format", "coco",
            "--quiet", "--out", out, "--set", f"camera.width={width}", "--set", f"camera.height={height}"]
    t0 = time.perf_counter()
    p = subprocess.run(args, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        print(f"learned_detector: {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}", file=sys.stderr)
        sys.exit(p.returncode)  # the CLI's: 2 for bad input
    return time.perf_counter() - t0


def concat(parts):
    return cn.CentreDataset(sum((p.images for p in parts), []), torch.cat([p.targets for p in parts]),
                            sum((p.names for p in parts), []))


def fmt_score(name, s):
    return (f"| {name} | {s['positives']} / {s['negatives']} | {s['detection_rate']:.3f} | "
            f"{s['found_rate']:.3f} | {s['median_error_px']:.2f} | {s['false_positives']} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="the lfsim executable")
    ap.add_argument("--out", required=True, help="folder for the datasets, the model and report.json")
    ap.add_argument("--scenes-dir", default="scenes")
    ap.add_argument("--photo-corpus", default="tests/data/photo-corpus")
    ap.add_argument("--train-count", type=int, default=500, help="images per training scene")
    ap.add_argument("--held-count", type=int, default=100, help="held-out images per scene")
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--width", type=int, default=16, help="the network's channels")
    # One thread: on a loaded machine two OpenMP threads wait for each other (a 160 x 120
    # frame took 224 ms on two threads, 5.7 ms on one, at load 8 on two cores).
    ap.add_argument("--threads", type=int, default=1, help="torch's threads")
    ap.add_argument("--loop-scenes", default="default,corridor,s-curve")
    ap.add_argument("--loop-duration", type=float, default=15.0, help="s per closed-loop run")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    os.makedirs(a.out, exist_ok=True)
    report = {"args": vars(a), "seconds": {}}
    w, h = 320, 240

    # Training data: the loop's own scene (its identifier look, every camera preset, 10 %
    # out of view) and the photo-corpus scene (every identifier look, wallpapers, lens and
    # ISP stages, distractors, occluded negatives). Held-out sets: the same scenes with
    # other seeds. The photo corpus subset (seed 3) is never trained on.
    gen_s = 0.0
    sets = {}
    for tag, scene in (("default", "default.yaml"), ("photo", "dataset-photo-corpus.yaml")):
        for part, count, seed in (("train", a.train_count, 11), ("held", a.held_count, 12)):
            out = os.path.join(a.out, f"{tag}-{part}")
            gen_s += make(a.cli, os.path.join(a.scenes_dir, scene), out, count, seed, w, h)
            sets[f"{tag}-{part}"] = cn.CentreDataset.from_coco(out)
    report["seconds"]["generate"] = gen_s
    train = concat([sets["default-train"], sets["photo-train"]])
    print(f"generated {len(train)} training images in {gen_s:.0f} s")

    torch.manual_seed(0)
    model = cn.CentreNet(width=a.width)
    t0 = time.perf_counter()
    history = cn.train(model, train, epochs=a.epochs, batch_size=32, lr=3e-3, seed=0, log=print)
    report["seconds"]["train"] = time.perf_counter() - t0
    report["loss"] = history
    torch.save(model.state_dict(), os.path.join(a.out, "model.pt"))
    print(f"trained {a.epochs} epochs in {report['seconds']['train']:.0f} s")

    # Offline scores: the model, the shipped detectors on the same images, the image centre.
    evals = {"default-held": sets["default-held"], "photo-held": sets["photo-held"],
             "corpus-render": cn.CentreDataset.from_labels(os.path.join(a.photo_corpus, "render")),
             "corpus-composite": cn.CentreDataset.from_labels(os.path.join(a.photo_corpus, "composite"))}
    report["offline"] = {}
    print("\n| set | detector | positives / negatives | within 3 px | found | median px | false positives |")
    print("|---|---|---|---|---|---|---|")
    for name, ds in evals.items():
        rows = {"learned": cn.score(cn.predict(model, ds), ds),
                "image centre": cn.score(cn.fixed_guess(ds, (w - 1) / 2, (h - 1) / 2), ds)}
        for mode in ("paper", "refined", "opencv_baseline"):
            preds = []
            for file in ds.names:
                d = lfsim.detect(lfsim.read_image(file), mode=mode)
                preds.append((d["u"], d["v"]) if d["found"] else None)
            rows[mode] = cn.score(preds, ds)
        report["offline"][name] = rows
        for det, s in rows.items():
            print(fmt_score(f"{name} | {det}", s))

    # Closed loop: each scene at 320 x 240, the same seed for every detector.
    report["loop"] = {}
    print("\n| scene | detector | detection rate | centre px (median) | position m (rmse) | "
          "follow range m (rmse) | vision ms / frame | leader lost |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.loop_scenes.split(","):
        scene = lfsim.Scene.load(os.path.join(a.scenes_dir, name + ".yaml"),
                                 overrides={"camera.width": w, "camera.height": h})
        for det in ("learned", "paper", "refined", "opencv_baseline"):
            callable_ = cn.make_detector(model) if det == "learned" else det
            m = lfsim.run(scene, seed=1, duration=a.loop_duration, detector=callable_)
            row = {k: m[k] for k in ("detection_rate", "centre_error_px_median", "position_error_m_rmse",
                                      "follow_range_error_m_rmse", "frames", "leader_lost", "false_detections")}
            row["vision_ms_per_frame"] = 1e3 * m["stage_seconds"]["vision"] / m["frames"]
            if det == "learned":
                t = callable_.timing
                row["callable_ms_per_call"] = 1e3 * t["seconds"] / max(1, t["calls"])
            report["loop"][f"{name}/{det}"] = row
            print(f"| {name} | {det} | {row['detection_rate']:.3f} | {row['centre_error_px_median']:.2f} | "
                  f"{row['position_error_m_rmse']:.4f} | {row['follow_range_error_m_rmse']:.4f} | "
                  f"{row['vision_ms_per_frame']:.2f} | {row['leader_lost']} |")
    with open(os.path.join(a.out, "report.json"), "w") as f:
        json.dump(report, f, indent=1)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (OSError, ValueError, KeyError, json.JSONDecodeError) as e:
        # A dataset or scene that cannot be read: one line, exit 2 (bad input).
        print(f"learned_detector: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(2)
