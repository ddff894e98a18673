"""Scenes from Python: the C++ loader's scenes and its one-line errors, as ValueError."""

import os

import pytest

import lfsim


def test_default_scene_and_overrides():
    base = lfsim.Scene.default()
    assert (base.camera_width, base.camera_height) == (640, 480)
    small = lfsim.Scene.default(overrides={"camera.width": 320, "camera.height": 240, "seed": 7})
    assert (small.camera_width, small.camera_height, small.seed) == (320, 240, 7)
    assert small.hash() != base.hash()


def test_yaml_text_is_the_default_scene(scenes_dir):
    with open(os.path.join(scenes_dir, "default.yaml")) as f:
        text = f.read()
    scene = lfsim.Scene.from_yaml(text, source="default.yaml")
    assert scene.canonical_text() == lfsim.Scene.default().canonical_text()
    assert scene.hash() == lfsim.Scene.default().hash()
    assert scene.source == "default.yaml"


def test_python_values_mean_what_set_text_means():
    # A list, a float, a bool and a string, against the text `--set key=VALUE` would carry.
    typed = {"world.size": [6.0, 5], "camera.rate_hz": 15.0, "world.walls": False,
             "leader_motion.type": "arc"}
    text = {"world.size": "[6, 5]", "camera.rate_hz": "15", "world.walls": "false",
            "leader_motion.type": "arc"}
    scene = lfsim.Scene.default(overrides=typed)
    assert scene.canonical_text() == lfsim.Scene.default(overrides=text).canonical_text()
    assert "world.size=[6,5]" in scene.canonical_text().splitlines()
    assert "world.walls=false" in scene.canonical_text().splitlines()


def test_load_shipped_scene(scenes_dir):
    scene = lfsim.Scene.load(os.path.join(scenes_dir, "corridor.yaml"), overrides={"camera.width": 320})
    assert scene.camera_width == 320
    assert scene.source.endswith("corridor.yaml")


def test_bad_key_is_the_cli_error(cli, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nworld:\n  sise: [4, 4]\n")
    with pytest.raises(ValueError) as e:
        lfsim.Scene.load(str(path))
    message = str(e.value)
    assert message.startswith(f"{path}:3:")
    assert "sise" in message
    code, _, err = cli("sim", str(path))
    assert code == 2
    assert err.strip() == f"lfsim sim: {message}"


def test_bad_override_value_is_the_cli_error(cli):
    with pytest.raises(ValueError) as e:
        lfsim.Scene.default(overrides={"camera.width": -5})
    assert "camera.width" in str(e.value)
    code, _, err = cli("sim", "--set", "camera.width=-5")
    assert code == 2
    assert err.strip() == f"lfsim sim: {e.value}"


@pytest.mark.parametrize(
    "overrides, words",
    [
        ({"no.such.key": 1}, ["no", "unknown key"]),
        ({"camera.width": {"a": 1}}, ["camera.width", "dict"]),
        ({3: 1}, ["3", "str"]),
        ([("camera.width", 1)], ["dict"]),
    ],
)
def test_bad_overrides_raise_value_error(overrides, words):
    with pytest.raises(ValueError) as e:
        lfsim.Scene.default(overrides=overrides)
    for w in words:
        assert w in str(e.value)


def test_missing_file_and_bad_yaml_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="nope.yaml"):
        lfsim.Scene.load(str(tmp_path / "nope.yaml"))
    with pytest.raises(ValueError, match="<mine>"):
        lfsim.Scene.from_yaml("world: [1, 2\n", source="<mine>")
