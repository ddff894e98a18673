"""The vision library on numpy images: the C++ detector's answer, and refusals naming the array."""

import json
import os

import numpy as np
import pytest

import lfsim

# sample.expected's tolerance column is its own; the CLI prints u, v rounded to 3 decimals.
CLI_ROUNDING_PX = 0.0005 + 1e-9


def checker_image(block=20, top_left=(100, 80), size=(240, 320)):
    """A grey image with the identifier, as the camera sees it: green | red over red | green (BGR)."""
    img = np.full((*size, 3), 128, np.uint8)
    x0, y0 = top_left
    green, red = (40, 200, 40), (40, 40, 200)
    img[y0:y0 + block, x0:x0 + block] = green
    img[y0:y0 + block, x0 + block:x0 + 2 * block] = red
    img[y0 + block:y0 + 2 * block, x0:x0 + block] = red
    img[y0 + block:y0 + 2 * block, x0 + block:x0 + 2 * block] = green
    return img


def test_golden_sample_frame(test_data_dir):
    img = lfsim.read_image(os.path.join(test_data_dir, "sample.png"))
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    with open(os.path.join(test_data_dir, "sample.expected")) as f:
        u, v, tol = (float(x) for x in f.read().split())
    d = lfsim.detect(img, mode="refined")
    assert d["found"]
    assert abs(d["u"] - u) <= tol and abs(d["v"] - v) <= tol


@pytest.mark.parametrize("mode", ["paper", "refined", "opencv_baseline"])
def test_same_answer_as_the_cli(cli, tmp_path, mode):
    img = checker_image()
    path = tmp_path / "checker.ppm"
    h, w, _ = img.shape
    path.write_bytes(f"P6\n{w} {h}\n255\n".encode() + img[:, :, ::-1].tobytes())  # PPM is R, G, B
    d = lfsim.detect(img, mode=mode)
    code, out, err = cli("detect", "--mode", mode, "--json", str(path))
    assert code == 0, err
    line = json.loads(out.splitlines()[0])
    assert d["found"] == line["found"]
    assert d["found"]
    assert abs(d["u"] - line["u"]) <= CLI_ROUNDING_PX
    assert abs(d["v"] - line["v"]) <= CLI_ROUNDING_PX


def test_refined_centre_of_a_synthetic_checker():
    # Blocks meet at the left/top edge of pixel column 120, row 100: u = 119.5, v = 99.5.
    tol_px = 0.1  # a noiseless, axis-aligned checker: the saddle fit is exact to well under this
    d = lfsim.detect(checker_image(), mode="refined")
    assert d["found"]
    assert abs(d["u"] - 119.5) <= tol_px and abs(d["v"] - 99.5) <= tol_px
    assert set(d) >= {"found", "u", "v", "marks", "roi", "block_px", "score", "candidates"}


def test_not_found_gives_nan():
    d = lfsim.detect(np.full((120, 160, 3), 128, np.uint8))
    assert not d["found"]
    assert np.isnan(d["u"]) and np.isnan(d["v"])


def test_read_only_array_is_accepted():
    img = checker_image()
    img.setflags(write=False)
    assert lfsim.detect(img)["found"]


@pytest.mark.parametrize(
    "image, words",
    [
        (np.zeros((40, 40, 3), np.float32), ["float32"]),
        (np.zeros((40, 40), np.uint8), ["(40, 40)"]),
        (np.zeros((40, 40, 4), np.uint8), ["(40, 40, 4)"]),
        (np.zeros((0, 40, 3), np.uint8), ["(0, 40, 3)"]),
        (np.zeros((40, 80, 3), np.uint8)[:, ::2], ["not C-contiguous"]),
        ([[[0, 0, 0]]], ["list"]),
    ],
)
def test_bad_images_raise_value_error(image, words):
    with pytest.raises(ValueError) as e:
        lfsim.detect(image)
    assert "H x W x 3 uint8" in str(e.value)
    for w in words:
        assert w in str(e.value)


def test_unknown_mode_raises_value_error():
    with pytest.raises(ValueError, match="nonsense"):
        lfsim.detect(checker_image(), mode="nonsense")


def test_read_image_errors_name_the_file(tmp_path):
    path = tmp_path / "broken.png"
    path.write_bytes(b"not an image")
    with pytest.raises(ValueError, match="broken.png"):
        lfsim.read_image(str(path))


def test_threads_detect_side_by_side():
    # The GIL is released inside detect: threads run the C++ detector at once and each gets
    # the answer a lone call gives.
    from concurrent.futures import ThreadPoolExecutor

    images = [checker_image(top_left=(60 + 10 * i, 50 + 7 * i)) for i in range(8)]
    alone = [lfsim.detect(img) for img in images]
    with ThreadPoolExecutor(max_workers=4) as pool:
        together = list(pool.map(lfsim.detect, images))
    assert together == alone
