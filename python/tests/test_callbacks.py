"""Python callables as the detector or the controller of a run (lfsim.run, lfsim.Simulation)."""

import numpy as np
import pytest

import lfsim

from test_run import SMALL, without_wall_clock

ORACLE = dict(SMALL, **{"controller.source": "oracle"})


def test_a_detector_callback_is_the_loops_detector():
    scene = lfsim.Scene.default(overrides=SMALL)
    seen = []

    def refined(image):
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8 and not image.flags.writeable
        seen.append(image.shape)
        d = lfsim.detect(image, mode="refined")
        return (d["u"], d["v"]) if d["found"] else None

    # The built-in refined detector through a Python callable: the same run, frame for frame.
    by_name = lfsim.run(scene, seed=2, duration=0.5)
    by_callable = lfsim.run(scene, seed=2, duration=0.5, detector=refined)
    assert len(seen) == by_name["frames"]
    assert without_wall_clock(by_callable) == without_wall_clock(by_name)

    # One that never finds the leader: no detections, so no measurements.
    blind = lfsim.run(scene, seed=2, duration=0.5, detector=lambda image: None)
    assert blind["detection_rate"] == 0.0
    assert by_name["detection_rate"] > 0.5


def test_a_controller_callback_drives_the_follower():
    scene = lfsim.Scene.default(overrides=ORACLE)
    calls = []

    def turn(t, measurement, odometry):
        calls.append((t, measurement, odometry))
        return (0.0, 1.0)

    sim = lfsim.Simulation(scene, seed=1, duration=0.5, controller=turn)
    start = sim.reset()["truth"]["follower"]
    obs = start
    while (o := sim.step()) is not None:
        obs = o
    end = obs["truth"]["follower"]
    assert end[2] - start[2] > 0.1  # turned left on the spot
    assert len(calls) == sim.result()["frames"]  # control at the camera rate, 30 Hz both
    assert calls[0][1] is not None and len(calls[0][1]["p_follower"]) == 2
    assert calls[-1][2][1] > 0.0  # odometry: turning left
    assert "python" in sim.frames_csv()


def test_callback_errors_reach_the_caller():
    scene = lfsim.Scene.default(overrides=ORACLE)

    class Boom(Exception):
        pass

    def boom(t, m, o):
        raise Boom("from the callback")

    with pytest.raises(Boom, match="from the callback"):
        lfsim.run(scene, duration=0.2, controller=boom)
    with pytest.raises(ValueError, match="controller callback returned 'fast'"):
        lfsim.run(scene, duration=0.2, controller=lambda t, m, o: "fast")
    with pytest.raises(ValueError, match="controller callback returned"):
        lfsim.run(scene, duration=0.2, controller=lambda t, m, o: (float("nan"), 0.0))
    with pytest.raises(ValueError, match="detector callback returned 3"):
        lfsim.run(lfsim.Scene.default(overrides=SMALL), duration=0.2, detector=lambda image: 3)
    with pytest.raises(ValueError, match="controller: None or a callable"):
        lfsim.run(scene, duration=0.2, controller=5)
    with pytest.raises(ValueError, match="detector: a name .* or a callable"):
        lfsim.Simulation(scene, detector=5)


def test_a_callback_cannot_step_its_own_run():
    scene = lfsim.Scene.default(overrides=ORACLE)
    holder = {}

    def reenter(t, measurement, odometry):
        holder["sim"].step()
        return (0.0, 0.0)

    sim = holder["sim"] = lfsim.Simulation(scene, controller=reenter)
    sim.reset()  # frame 0 is taken before its control tick: no call yet
    with pytest.raises(RuntimeError, match="running a step in another call"):
        sim.step()


def test_a_source_callback_is_the_loops_measurement():
    scene = lfsim.Scene.default(overrides=SMALL)
    rho = scene.controller["desired_range_m"]
    images = []

    def ahead(t, image):
        images.append(image.shape)
        return (0.0, rho, [[1e-4, 0.0], [0.0, 1e-4]])

    # Told every frame that the leader is exactly where it should be, the follower stays put.
    sim = lfsim.Simulation(scene, seed=1, duration=0.5, source=ahead)
    start = sim.reset()["truth"]["follower"]
    obs = start
    while (o := sim.step()) is not None:
        obs = o
    assert obs["measurement"]["p_follower"] == (0.0, rho)
    assert max(abs(a - b) for a, b in zip(obs["truth"]["follower"][:2], start[:2])) < 0.01
    assert len(images) == sim.result()["frames"] and images[0] == (120, 160, 3)
    metrics = sim.result()
    assert metrics["source"] == "python" and "calibration" not in metrics
    rows = sim.frames_csv().splitlines()
    header = rows[0].split(",")
    assert all(float(r.split(",")[header.index("meas_y")]) == rho for r in rows[1:])

    assert lfsim.run(scene, duration=0.2, source=lambda t, image: None)["detection_rate"] == 0.0


@pytest.mark.parametrize("returned, match", [
    ("ahead", "source callback returned 'ahead'"),
    ((0.0,), "source callback returned"),
    ((0.0, float("inf")), r"\(x, y\)"),
    ((0.0, 0.6, [[1.0, 0.5], [0.0, 1.0]]), "symmetric"),
    ((0.0, 0.6, [[-1.0, 0.0], [0.0, 1.0]]), "positive definite"),
    ((0.0, 0.6, [1.0, 0.0]), "2 x 2"),
])
def test_bad_source_returns_raise_value_error(returned, match):
    with pytest.raises(ValueError, match=match):
        lfsim.run(lfsim.Scene.default(overrides=SMALL), duration=0.2, source=lambda t, image: returned)


def test_source_and_detector_callables_do_not_go_together():
    with pytest.raises(ValueError, match="give one of them"):
        lfsim.run(lfsim.Scene.default(overrides=SMALL), detector=lambda im: None, source=lambda t, im: None)
    with pytest.raises(ValueError, match="source: None or a callable"):
        lfsim.Simulation(lfsim.Scene.default(overrides=SMALL), source="oracle")


def test_the_pnp_source_runs_by_name_and_refuses_a_centre_callback():
    # 320x240: at 160x120 the default plate's tag (15 px) is below what apriltag finds.
    tag = {"camera.width": 320, "camera.height": 240, "leader.identifier.kind": "apriltag", "controller.source": "pnp"}
    scene = lfsim.Scene.default(overrides=tag)
    metrics = lfsim.run(scene, seed=2, duration=0.5, detector="apriltag")
    assert metrics["source"] == "pnp" and metrics["detection_rate"] > 0.5
    # A callable gives a centre only; the pose needs the tag's four corners.
    with pytest.raises(ValueError, match="controller.source pnp needs the tag's corners"):
        lfsim.run(scene, seed=2, duration=0.5, detector=lambda image: None)
    # The default detector, refined, finds the checker: it has no corners to give.
    with pytest.raises(ValueError, match="detector 'refined' gives no apriltag corners"):
        lfsim.run(scene, seed=2, duration=0.5)
