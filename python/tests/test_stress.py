"""lfsim.stress: lfsim stress's sweeps and outputs, options as the grid file's keys."""

import json

import pytest

import lfsim

# A small sweep: one value per axis but distance, one detector, few images, no photo rate.
SMALL = {"quick": True, "samples": 2, "negatives": 1, "photo_samples": 0, "detectors": ["refined"],
         "casts": [1], "illuminations": [1], "temperatures": [5500], "noises": [0], "blurs": [0],
         "jpegs": [100], "distances": [0.8, 1.6], "angles": [0], "appearances": ["white-primary"],
         "backgrounds": ["enclosure"]}


def _small_scene():
    return lfsim.Scene.default({"camera.width": 160, "camera.height": 120})


def _without_seconds(summary):
    summary = dict(summary)
    summary["_grid"] = {k: v for k, v in summary["_grid"].items() if k != "seconds"}
    return summary


def test_stress_gives_the_cli_outputs(cli, tmp_path):
    got = lfsim.stress(_small_scene(), **SMALL)
    assert set(got) == {"summary", "results_csv", "transfer_csv", "report"}
    assert "refined" in got["summary"]
    grid = tmp_path / "grid.json"
    grid.write_text(json.dumps(SMALL))
    out = tmp_path / "st"
    code, stdout, stderr = cli("stress", "--set", "camera.width=160", "--set", "camera.height=120",
                               "--grid", str(grid), "--out", str(out), "--json")
    assert code == 0, stderr
    assert got["results_csv"] == (out / "results.csv").read_text()
    assert got["transfer_csv"] == (out / "transfer.csv").read_text()
    assert _without_seconds(got["summary"]) == _without_seconds(json.loads(stdout))


@pytest.mark.parametrize("options, message", [
    ({"samplez": 3}, "samplez"),
    ({"samples": 0}, "samples"),
    ({"distances": [-1]}, "distances"),
    ({"detectors": ["nope"]}, "nope"),
])
def test_bad_options_raise_value_error_naming_the_key(options, message):
    with pytest.raises(ValueError, match=message):
        lfsim.stress(_small_scene(), **options)
