"""lfsim.Simulation: the closed loop one camera frame at a time, the same loop as `lfsim run`."""

import hashlib
import json
import math
import threading

import numpy as np
import pytest

import lfsim

from test_run import SMALL, without_wall_clock

ORACLE = dict(SMALL, **{"controller.source": "oracle"})


def image_digest(images):
    h = hashlib.sha256()
    for image in images:
        h.update(image.tobytes())
    return h.hexdigest()


def test_stepping_to_the_end_gives_the_cli_run(cli, tmp_path):
    sim = lfsim.Simulation(lfsim.Scene.default(overrides=SMALL), seed=3, duration=1.0)
    frames = 0
    obs = sim.reset()
    while obs is not None:
        frames += 1
        obs = sim.step()
    assert sim.done
    assert sim.step() is None
    out = tmp_path / "out"
    code, _, err = cli("run", "--set", "camera.width=160", "--set", "camera.height=120", "--set", "seed=3",
                       "--duration", "1", "--out", str(out))
    assert code in (0, 1), err
    with open(out / "metrics.json") as f:
        expected = json.load(f)
    metrics = sim.result()
    assert metrics["frames"] == frames
    assert without_wall_clock(metrics) == without_wall_clock(expected)
    assert sim.frames_csv() == (out / "frames.csv").read_text()
    assert len(sim.frames()["t"]) == frames


def test_observation_holds_the_frame():
    scene = lfsim.Scene.default(overrides=ORACLE)
    sim = lfsim.Simulation(scene, seed=1, duration=1.0)
    obs = sim.reset()
    for k in range(4):
        assert obs["frame"] == k
        assert obs["t"] == pytest.approx(k / scene.camera_rate_hz, abs=0.01)
        image = obs["image"]
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        assert not image.flags.writeable  # the camera's buffer: auto-exposure meters it
        assert not image.flags.owndata  # a view, not a copy
        labels, truth = obs["labels"], obs["truth"]
        assert set(labels) == {"visible", "occluded_fraction", "centre_px", "grid_px", "block_px", "relative"}
        assert labels["relative"] == pytest.approx(truth["p_follower"])
        if labels["visible"]:
            assert labels["grid_px"].shape == (9, 2)
            # The middle grid point is the identifier's centre (docs/datasets.md).
            assert tuple(labels["grid_px"][4]) == pytest.approx(labels["centre_px"])
        # The oracle measures the true position, with noise of a few cm at most.
        assert obs["measurement"] is not None
        assert math.dist(obs["measurement"]["p_follower"], truth["p_follower"]) < 0.1
        obs = sim.step()
    # The view is the image the detector sees: lfsim.detect on a copy finds what it finds.
    assert lfsim.detect(np.array(image))["found"] == labels["visible"]


def test_reset_starts_again_and_seed_replaces_the_scenes():
    scene = lfsim.Scene.default(overrides=ORACLE)

    def first_frames(sim, seed=None):
        obs = sim.reset(seed=seed)
        images = [np.array(obs["image"])]
        for _ in range(3):
            images.append(np.array(sim.step(0.3, 0.4)["image"]))
        return image_digest(images)

    sim = lfsim.Simulation(scene, seed=1)
    a = first_frames(sim)
    assert first_frames(sim) == a
    b = first_frames(sim, seed=2)
    assert b != a  # the camera noise is seeded
    assert first_frames(lfsim.Simulation(scene, seed=2)) == b


def test_callers_command_drives_the_follower():
    scene = lfsim.Scene.default(overrides=ORACLE)

    def drive(v, omega):
        sim = lfsim.Simulation(scene, seed=1, duration=1.0)
        start = sim.reset()["truth"]["follower"]
        for _ in range(15):
            obs = sim.step(v, omega)
        return start, obs["truth"]["follower"], sim.frames_csv()

    start, end, csv = drive(0.0, 0.0)
    assert math.dist(start[:2], end[:2]) < 1e-6
    start, end, csv = drive(0.0, 1.0)
    assert end[2] - start[2] > 0.1  # turned left, on the spot
    assert math.dist(start[:2], end[:2]) < 0.01
    rows = csv.splitlines()
    header = rows[0].split(",")
    state = header.index("controller_state")
    assert {r.split(",")[state] for r in rows[1:-1]} == {"external"}
    assert drive(0.0, 1.0)[2] == csv  # the same commands, the same bytes


def test_bad_use_raises_value_error():
    scene = lfsim.Scene.default(overrides=ORACLE)
    sim = lfsim.Simulation(scene)
    with pytest.raises(ValueError, match="reset"):
        sim.step()
    with pytest.raises(ValueError, match="reset"):
        sim.result()
    sim.reset()
    with pytest.raises(ValueError, match="together"):
        sim.step(0.1)
    with pytest.raises(ValueError, match="finite"):
        sim.step(float("nan"), 0.0)
    with pytest.raises(ValueError, match="duration"):
        lfsim.Simulation(scene, duration=-1.0)
    with pytest.raises(ValueError, match="nonsense"):
        lfsim.Simulation(scene, detector="nonsense")


def test_threads():
    scene = lfsim.Scene.default(overrides=ORACLE)

    def digest(sim, steps=10):
        h = hashlib.sha256(sim.reset()["image"].tobytes())
        for _ in range(steps):
            h.update(sim.step()["image"].tobytes())
        return h.hexdigest()

    alone = digest(lfsim.Simulation(scene, seed=1))
    # Two Simulations stepped side by side in two threads (the GIL is released in the loop)
    # give the bytes of one alone.
    out = {}
    workers = [threading.Thread(target=lambda k=k: out.update({k: digest(lfsim.Simulation(scene, seed=1))}))
               for k in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert out == {0: alone, 1: alone}

    # A Simulation steps in the thread that reset it: its GL context is current there.
    sim = lfsim.Simulation(scene, seed=1)
    sim.reset()
    errors = []

    def step_elsewhere():
        try:
            sim.step()
        except RuntimeError as e:
            errors.append(str(e))
        errors.append(digest(sim))  # reset in this thread, then it steps here

    w = threading.Thread(target=step_elsewhere)
    w.start()
    w.join()
    assert "reset in another thread" in errors[0] and errors[1] == alone
    # Dropped in a thread other than its renderer's, it goes quietly (the context goes with it).
    made = []
    w = threading.Thread(target=lambda: made.append(lfsim.Simulation(scene, seed=1)) or made[0].reset())
    w.start()
    w.join()
    del made[:]
    assert digest(lfsim.Simulation(scene, seed=1)) == alone
