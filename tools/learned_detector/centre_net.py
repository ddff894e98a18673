"""A small CNN that finds the identifier's centre, trained on lfsim datasets
(docs/learned-detector.md).

Readers (standard library only: json, tarfile) over the two dataset formats of
docs/datasets.md, a heat-map network, its training loop, its evaluation and the detector
callable that `lfsim.run(..., detector=...)` takes.

Pixel convention: OpenCV's, as the labels' `identifier.centre_px` (docs/frames.md): (0, 0)
is the centre of the top-left pixel. COCO keypoints measure from the image's corner, so
`u = x_coco - 0.5` (docs/datasets.md, "coco").
"""

import json
import math
import os
import statistics
import tarfile
import tempfile
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import lfsim

# The network sees the image averaged over SCALE x SCALE pixel blocks and predicts on a grid
# of one cell per STRIDE input pixels: with SCALE 2 and STRIDE 4 a 320 x 240 frame is a
# 160 x 120 input and a 40 x 30 grid, one cell per 8 x 8 image pixels.
SCALE = 2
STRIDE = 4
# A detection within this distance of the labelled centre counts as found (px, image).
HIT_RADIUS_PX = 3.0


def _to_input(bgr):
    """H x W x 3 uint8 (B, G, R) -> 3 x H/SCALE x W/SCALE float32 in [0, 1], R, G, B."""
    h, w = bgr.shape[0] // SCALE * SCALE, bgr.shape[1] // SCALE * SCALE
    a = bgr[:h, :w, ::-1].astype(np.float32) / 255.0
    a = a.reshape(h // SCALE, SCALE, w // SCALE, SCALE, 3).mean(axis=(1, 3))
    return torch.from_numpy(np.ascontiguousarray(a.transpose(2, 0, 1)))


class CentreDataset(torch.utils.data.Dataset):
    """Samples (image tensor, target): target is (present, u, v) with u, v in image pixels
    (OpenCV convention) and present 0 for a negative (`identifier.visible` false, or no
    centre in the image). Images are decoded once, when the reader is made."""

    def __init__(self, images, targets, names):
        self.images = images      # list of 3 x h x w float tensors
        self.targets = targets    # N x 3 float tensor: present, u, v
        self.names = names        # the sample's file, for reports

    def __len__(self):
        return len(self.images)

    def __getitem__(self, i):
        return self.images[i], self.targets[i]

    @staticmethod
    def _target(visible, centre, width, height):
        inside = centre is not None and -0.5 <= centre[0] < width - 0.5 and -0.5 <= centre[1] < height - 0.5
        if visible and inside:
            return [1.0, float(centre[0]), float(centre[1])]
        return [0.0, 0.0, 0.0]

    @classmethod
    def from_coco(cls, root):
        """A coco-format dataset: ROOT/annotations.json, images under ROOT/images. Images
        with no annotation are negatives; the centre is grid point `g11`, the checker's
        middle crossing (docs/datasets.md: the category has no keypoint of its own for it)."""
        path = os.path.join(root, "annotations.json")
        with open(path) as f:
            coco = json.load(f)
        names = [c["keypoints"] for c in coco["categories"]]
        if not names or "g11" not in names[0]:
            raise ValueError(f"{path}: categories[0].keypoints has no 'g11' (the identifier's centre)")
        k = 3 * names[0].index("g11")
        ann = {a["image_id"]: a for a in coco["annotations"]}
        images, targets, files = [], [], []
        for im in sorted(coco["images"], key=lambda e: e["id"]):
            file = os.path.join(root, "images", im["file_name"])
            a = ann.get(im["id"])
            centre, visible = None, False
            if a is not None:
                x, y, v = a["keypoints"][k:k + 3]
                visible = v > 0
                centre = (x - 0.5, y - 0.5)
            images.append(_to_input(lfsim.read_image(file)))
            targets.append(cls._target(visible, centre, im["width"], im["height"]))
            files.append(file)
        return cls(images, torch.tensor(targets), files)

    @classmethod
    def from_labels(cls, root):
        """A folder-format dataset (ROOT/index.jsonl, images/, labels/), such as the photo
        corpus of tests/data/photo-corpus."""
        images, targets, files = [], [], []
        with open(os.path.join(root, "index.jsonl")) as f:
            entries = [json.loads(line) for line in f if line.strip()]
        for e in entries:
            with open(os.path.join(root, e["labels"])) as f:
                lab = json.load(f)
            img = lfsim.read_image(os.path.join(root, e["image"]))
            ident = lab["identifier"]
            images.append(_to_input(img))
            targets.append(cls._target(ident["visible"], ident["centre_px"], img.shape[1], img.shape[0]))
            files.append(os.path.join(root, e["image"]))
        return cls(images, torch.tensor(targets), files)

    @classmethod
    def from_webdataset(cls, root):
        """A webdataset-format dataset: every ROOT/*.tar, each sample a KEY.png or KEY.jpg
        and a KEY.json (its label) adjacent. Members are grouped by key (the name up to the
        first dot), as the webdataset library groups them."""
        samples = {}
        tars = sorted(n for n in os.listdir(root) if n.endswith(".tar"))
        if not tars:
            raise ValueError(f"{root}: no .tar files")
        with tempfile.TemporaryDirectory() as tmp:
            for t in tars:
                with tarfile.open(os.path.join(root, t)) as tf:
                    for m in tf:
                        if not m.isfile():
                            continue
                        key, _, ext = m.name.partition(".")
                        data = tf.extractfile(m).read()
                        s = samples.setdefault(key, {"tar": t})
                        if ext == "json":
                            s["label"] = json.loads(data)
                        elif ext in ("png", "jpg"):
                            # lfsim.read_image reads files: the image passes through one.
                            file = os.path.join(tmp, "image." + ext)
                            with open(file, "wb") as out:
                                out.write(data)
                            s["image"] = lfsim.read_image(file)
            images, targets, files = [], [], []
            for key in sorted(samples):
                s = samples[key]
                if "label" not in s or "image" not in s:
                    raise ValueError(f"{root}/{s['tar']}: sample {key} lacks its image or its label")
                ident = s["label"]["identifier"]
                img = s["image"]
                images.append(_to_input(img))
                targets.append(cls._target(ident["visible"], ident["centre_px"], img.shape[1], img.shape[0]))
                files.append(f"{s['tar']}:{key}")
        return cls(images, torch.tensor(targets), files)


class CentreNet(nn.Module):
    """Heat-map head: a score per grid cell plus one 'absent' score, one softmax over all
    of them (so a negative image is a class of its own, not a low peak), and a sub-cell
    offset (dx, dy in cells, in [0, 1]) per cell. The dilated layers widen the receptive
    field (about 60 input pixels) without more downsampling."""

    def __init__(self, width=24):
        super().__init__()
        c = width

        def block(i, o, stride=1, dilation=1):
            return nn.Sequential(nn.Conv2d(i, o, 3, stride, padding=dilation, dilation=dilation, bias=False),
                                 nn.BatchNorm2d(o), nn.ReLU(inplace=True))

        self.features = nn.Sequential(block(3, c // 2), block(c // 2, c, 2), block(c, c, 2),
                                      block(c, c, 1, 2), block(c, c, 1, 4), block(c, c, 1, 8))
        self.head = nn.Conv2d(c, 3, 1)        # cell score, dx, dy
        self.absent = nn.Linear(c, 1)         # from the globally pooled features

    def forward(self, x):
        f = self.features(x)
        h = self.head(f)
        score = h[:, 0].flatten(1)                                        # N x (gh * gw)
        absent = self.absent(f.mean(dim=(2, 3)))                          # N x 1
        offset = torch.sigmoid(h[:, 1:3])                                 # N x 2 x gh x gw
        return torch.cat([score, absent], dim=1), offset


def _cells(targets, grid_w, grid_h):
    """The target's class (cell index, or grid_w * grid_h for absent) and its sub-cell
    offset. Image pixel u (OpenCV) is input coordinate (u + 0.5) / SCALE - 0.5 (pixel
    centres), grid coordinate g = (u + 0.5) / (SCALE * STRIDE): cell floor(g), offset g -
    floor(g)."""
    cell_px = SCALE * STRIDE
    gx = (targets[:, 1] + 0.5) / cell_px
    gy = (targets[:, 2] + 0.5) / cell_px
    cx = gx.floor().clamp(0, grid_w - 1)
    cy = gy.floor().clamp(0, grid_h - 1)
    present = targets[:, 0] > 0.5
    cls = torch.where(present, (cy * grid_w + cx).long(), torch.full_like(cx, grid_w * grid_h).long())
    return cls, present, torch.stack([gx - cx, gy - cy], dim=1)


def loss_fn(model_out, targets):
    logits, offset = model_out
    gh, gw = offset.shape[2], offset.shape[3]
    cls, present, off_t = _cells(targets, gw, gh)
    loss = F.cross_entropy(logits, cls)
    if present.any():
        idx = cls[present]
        o = offset[present].flatten(2)                                    # n x 2 x cells
        o = o.gather(2, idx.view(-1, 1, 1).expand(-1, 2, 1)).squeeze(2)  # n x 2
        loss = loss + 4.0 * F.smooth_l1_loss(o, off_t[present], beta=0.1)
    return loss


def decode(model_out, threshold=0.5):
    """Per image: (u, v) in image pixels, or None when the 'absent' class holds at least
    `threshold` of the probability; else the most probable cell plus its offset."""
    logits, offset = model_out
    gh, gw = offset.shape[2], offset.shape[3]
    p = torch.softmax(logits, dim=1)
    out = []
    for i in range(p.shape[0]):
        best = int(torch.argmax(p[i, :-1]))
        if float(p[i, -1]) >= threshold:
            out.append(None)
            continue
        cy, cx = divmod(best, gw)
        dx, dy = (float(t) for t in offset[i, :, cy, cx])
        cell_px = SCALE * STRIDE
        out.append(((cx + dx) * cell_px - 0.5, (cy + dy) * cell_px - 0.5))
    return out


def train(model, dataset, *, epochs, batch_size=32, lr=3e-3, seed=0, log=None):
    """Adam with a cosine schedule; returns the mean loss of each epoch. Deterministic for
    a given seed, thread count and data."""
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, generator=gen)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    steps = max(1, epochs * len(loader))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=steps, pct_start=0.15)
    history = []
    for epoch in range(epochs):
        model.train()
        total, n = 0.0, 0
        for x, t in loader:
            x = _augment(x, gen)
            opt.zero_grad()
            loss = loss_fn(model(x), t)
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss) * len(x)
            n += len(x)
        history.append(total / n)
        if log:
            log(f"epoch {epoch + 1}/{epochs}: loss {history[-1]:.4f}")
    return history


def _augment(x, gen):
    """Brightness and per-channel gain jitter (the camera presets and lights vary both);
    no geometric change, so the targets stay as labelled."""
    n = x.shape[0]
    gain = 0.6 + 0.8 * torch.rand(n, 1, 1, 1, generator=gen)
    tint = 0.85 + 0.3 * torch.rand(n, 3, 1, 1, generator=gen)
    return (x * gain * tint).clamp(0, 1)


@torch.no_grad()
def predict(model, dataset, batch_size=64):
    model.eval()
    out = []
    for i in range(0, len(dataset), batch_size):
        x = torch.stack([dataset.images[j] for j in range(i, min(len(dataset), i + batch_size))])
        out += decode(model(x))
    return out


@torch.no_grad()
def mean_loss(model, dataset, batch_size=64):
    model.eval()
    total = 0.0
    for i in range(0, len(dataset), batch_size):
        x = torch.stack(dataset.images[i:i + batch_size])
        t = dataset.targets[i:i + batch_size]
        total += float(loss_fn(model(x), t)) * len(x)
    return total / len(dataset)


def score(predictions, dataset):
    """Detection rate within HIT_RADIUS_PX and the median centre error over positives;
    false positives over negatives."""
    errors, hits, found, fp = [], 0, 0, 0
    positives = int((dataset.targets[:, 0] > 0.5).sum())
    for p, t in zip(predictions, dataset.targets.tolist()):
        if t[0] < 0.5:
            fp += p is not None
            continue
        if p is None:
            continue
        found += 1
        e = math.hypot(p[0] - t[1], p[1] - t[2])
        errors.append(e)
        hits += e <= HIT_RADIUS_PX
    return {
        "positives": positives,
        "negatives": len(dataset) - positives,
        "detection_rate": hits / positives if positives else float("nan"),
        "found_rate": found / positives if positives else float("nan"),
        "median_error_px": statistics.median(errors) if errors else float("nan"),
        "false_positives": fp,
    }


def fixed_guess(dataset, u, v):
    """Every image answered with the same point (e.g. the image centre)."""
    return [(u, v)] * len(dataset)


def make_detector(model):
    """The callable `lfsim.run(..., detector=...)` takes: BGR image -> None or (u, v)."""
    model.eval()
    timing = {"calls": 0, "seconds": 0.0}

    @torch.no_grad()
    def detector(image):
        t0 = time.perf_counter()
        r = decode(model(_to_input(image).unsqueeze(0)))[0]
        timing["calls"] += 1
        timing["seconds"] += time.perf_counter() - t0
        return r

    detector.timing = timing
    return detector
