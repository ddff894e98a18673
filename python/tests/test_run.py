"""A whole closed-loop run from Python: metrics.json's content, as `lfsim run` writes it."""

import csv
import json
import math

import numpy as np
import pytest

import lfsim

# Wall-clock measurements differ between any two runs; everything else is deterministic.
WALL_CLOCK_KEYS = {"wall_seconds", "realtime_factor", "stage_seconds"}
SMALL = {"camera.width": 160, "camera.height": 120}


def without_wall_clock(d):
    if isinstance(d, dict):
        return {k: without_wall_clock(v) for k, v in d.items() if k not in WALL_CLOCK_KEYS}
    if isinstance(d, list):
        return [without_wall_clock(v) for v in d]
    return d


def test_run_gives_the_cli_metrics(cli, tmp_path):
    metrics = lfsim.run(lfsim.Scene.default(overrides=SMALL), seed=3, duration=1.0)
    assert metrics["frames"] > 0
    out = tmp_path / "out"
    code, _, err = cli("run", "--set", "camera.width=160", "--set", "camera.height=120", "--set", "seed=3",
                       "--duration", "1", "--out", str(out))
    assert code in (0, 1), err
    with open(out / "metrics.json") as f:
        expected = json.load(f)
    assert without_wall_clock(metrics) == without_wall_clock(expected)


@pytest.mark.parametrize("duration", [0.0, -1.0, 2e5, float("nan")])
def test_bad_duration_raises_value_error(duration):
    with pytest.raises(ValueError, match="duration"):
        lfsim.run(lfsim.Scene.default(overrides=SMALL), duration=duration)


def test_unknown_detector_raises_value_error():
    with pytest.raises(ValueError, match="nonsense"):
        lfsim.run(lfsim.Scene.default(overrides=SMALL), duration=0.1, detector="nonsense")


def test_run_gives_the_cli_frame_records(cli, tmp_path):
    metrics, frames = lfsim.run(lfsim.Scene.default(overrides=SMALL), seed=3, duration=0.5, frames=True)
    out = tmp_path / "out"
    code, _, err = cli("run", "--set", "camera.width=160", "--set", "camera.height=120", "--set", "seed=3",
                       "--duration", "0.5", "--out", str(out))
    assert code in (0, 1), err
    with open(out / "frames.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(frames) == list(rows[0])  # the same columns in the same order
    assert len(rows) == metrics["frames"] == len(frames["t"])
    for name, column in frames.items():
        cells = [r[name] for r in rows]
        if name == "controller_state":
            assert column == cells
        elif name in ("found", "visible"):
            assert column.dtype == np.bool_ and column.tolist() == [c == "1" for c in cells]
        else:
            # frames.csv writes shortest round-trip decimals: the same doubles, NaN for empty.
            expected = [float(c) if c else math.nan for c in cells]
            np.testing.assert_array_equal(column, np.array(expected), err_msg=name)
