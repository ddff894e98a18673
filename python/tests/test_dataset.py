"""lfsim.dataset: lfsim dataset's writer, the keywords as its flags."""

import os

import pytest

import lfsim


def _tree(root):
    files = {}
    for base, _, names in os.walk(root):
        for name in names:
            path = os.path.join(base, name)
            with open(path, "rb") as f:
                files[os.path.relpath(path, root)] = f.read()
    return files


@pytest.mark.parametrize("fmt", ["coco", "webdataset", "yolo"])
def test_dataset_gives_the_cli_bytes(cli, scenes_dir, tmp_path, fmt):
    scene_file = os.path.join(scenes_dir, "straight.yaml")
    got = lfsim.dataset(lfsim.Scene.load(scene_file), str(tmp_path / "py"), 6, format=fmt, jobs=2)
    assert got["written"] == 6 and got["skipped"] == 0
    code, _, err = cli("dataset", scene_file, "--count", "6", "--format", fmt, "--jobs", "1", "--quiet",
                       "--out", str(tmp_path / "cli"))
    assert code == 0, err
    py, ref = _tree(tmp_path / "py"), _tree(tmp_path / "cli")
    assert sorted(py) == sorted(ref)
    for name in ref:
        assert py[name] == ref[name], name
    # A rerun resumes: nothing left to make.
    again = lfsim.dataset(lfsim.Scene.load(scene_file), str(tmp_path / "py"), 6, format=fmt)
    assert again["written"] == 0 and again["skipped"] == 6


@pytest.mark.parametrize("kwargs, message", [
    ({"format": "zip"}, "zip"),
    ({"shard": "2/2"}, "shard '2/2'"),
    ({"image": "gif"}, "gif"),
    ({"missing_points": "nan"}, "nan"),
    ({"jpeg_quality": 0, "image": "jpg"}, "jpeg-quality"),
    ({"source": "photo"}, "photo"),
])
def test_bad_arguments_raise_value_error_and_write_nothing(tmp_path, kwargs, message):
    out = tmp_path / "ds"
    with pytest.raises(ValueError, match=message):
        lfsim.dataset(lfsim.Scene.default(), str(out), 2, **kwargs)
    assert not out.exists()


def test_count_zero_raises_value_error(tmp_path):
    with pytest.raises(ValueError, match="count"):
        lfsim.dataset(lfsim.Scene.default(), str(tmp_path / "ds"), 0)
