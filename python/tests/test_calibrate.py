"""lfsim.calibrate and lfsim.measure on numpy arrays, against a pinhole camera built here.

The reference: a camera 0.2 m above the identifier plane, 0.1 m behind the follower frame's
origin, looking along Y, fx = fy = 500 px, principal point (319.5, 239.5). A plane point
(x, y) is then seen at u = fx x / (y + 0.1) + cx, v = fy 0.2 / (y + 0.1) + cy, whose paper form
(m9 = 1) is m = (10 fx, 10 cx, cx, 0, 10 cy, 10 fy 0.2 + cy, 0, 10).
"""

import numpy as np
import pytest

import lfsim

FX, CX, CY, HEIGHT, BACK = 500.0, 319.5, 239.5, 0.2, 0.1
M_TRUE = np.array([FX / BACK, CX / BACK, CX, 0.0, CY / BACK, FX * HEIGHT / BACK + CY, 0.0, 1.0 / BACK])
# Exact correspondences leave only rounding: relative error of m well below 1e-9.
REL_TOL_M = 1e-7
POSITION_TOL_M = 1e-9  # m, eq. (8) on exact pixels


def pixel(x, y):
    return FX * x / (y + BACK) + CX, FX * HEIGHT / (y + BACK) + CY


def grid_points():
    rows = []
    for x in np.linspace(-0.3, 0.3, 4):
        for y in np.linspace(0.4, 1.6, 5):
            rows.append((x, y, *pixel(x, y)))
    return np.array(rows)


@pytest.mark.parametrize("objective", ["joint", "plane", "image"])
def test_calibrate_recovers_the_camera(objective):
    r = lfsim.calibrate(grid_points(), objective=objective)
    h = r["homography"]
    assert isinstance(h, lfsim.Homography) and h.depth_sign == 1
    np.testing.assert_allclose(h.m, M_TRUE, rtol=REL_TOL_M, atol=REL_TOL_M * np.abs(M_TRUE).max())
    assert r["rms_px"] < 1e-6 and r["rms_world_lm_m"] < 1e-9
    assert r["residual_px"].shape == (20,) and r["residual_world_m"].shape == (20,)
    np.testing.assert_allclose(h.matrix(), np.append(M_TRUE, 1.0).reshape(3, 3), rtol=REL_TOL_M, atol=1e-6)
    assert h.project(0.1, 0.7) == pytest.approx(pixel(0.1, 0.7), abs=1e-6)


def test_measure_inverts_the_camera():
    h = lfsim.Homography(M_TRUE)
    one = lfsim.measure(h, pixel(0.15, 0.9))
    assert one["ok"] is True and one["reason"] == ""
    assert one["p_follower"] == pytest.approx([0.15, 0.9], abs=POSITION_TOL_M)
    # Covariance J sigma^2 J^T: symmetric, positive, scaling with sigma_px^2.
    cov = one["covariance"]
    assert cov.shape == (2, 2) and cov[0, 1] == pytest.approx(cov[1, 0]) and np.all(np.linalg.eigvalsh(cov) > 0)
    quadruple = lfsim.measure(h, pixel(0.15, 0.9), sigma_px=1.0)["covariance"]
    np.testing.assert_allclose(quadruple, 4 * cov, rtol=1e-12)

    # Many at once. The horizon is the row v = cy; 0.3 px below it is within the 1 px margin,
    # and v = 100 px (above it) is the image of points behind the camera.
    pixels = np.array([pixel(0.15, 0.9), pixel(-0.2, 1.3), (320.0, CY + 0.3), (320.0, 100.0)])
    many = lfsim.measure(h, pixels)
    assert many["ok"].tolist() == [True, True, False, False]
    np.testing.assert_allclose(many["p_follower"][:2], [[0.15, 0.9], [-0.2, 1.3]], atol=POSITION_TOL_M)
    assert np.all(np.isnan(many["p_follower"][2:])) and np.all(np.isnan(many["covariance"][2:]))
    assert many["reason"] == ["", "", "at or beyond the horizon", "behind the camera"]


@pytest.mark.parametrize("points, match", [
    (np.zeros((3, 4)), "4"),                                        # too few
    (np.zeros((6, 3)), r"N x 4 .*shape \(6, 3\)"),
    ("text", "numeric array"),
    (np.array([[0.0, 0.5, 1.0, 2.0]] * 5), "distinct|duplicate"),
    (np.array([(x, 1.0, *pixel(x, 1.0)) for x in np.linspace(-0.3, 0.3, 6)]), "one line"),
])
def test_calibrate_refuses_bad_points(points, match):
    with pytest.raises(ValueError, match=match):
        lfsim.calibrate(points)


def test_calibrate_refuses_non_finite_and_bad_options():
    p = grid_points()
    p[3, 2] = np.nan
    with pytest.raises(ValueError):
        lfsim.calibrate(p)
    with pytest.raises(ValueError, match="objective 'nonsense'"):
        lfsim.calibrate(grid_points(), objective="nonsense")
    with pytest.raises(ValueError, match="sigma"):
        lfsim.calibrate(grid_points(), sigma_px=0.0, sigma_m=0.0)


def test_measure_and_homography_refuse_bad_input():
    h = lfsim.Homography(M_TRUE)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        lfsim.measure(h, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="row 1"):
        lfsim.measure(h, [[1.0, 2.0], [np.inf, 2.0]])
    with pytest.raises(ValueError, match="sigma_px"):
        lfsim.measure(h, [1.0, 2.0], sigma_px=-1.0)
    with pytest.raises(ValueError, match="m1..m8"):
        lfsim.Homography(M_TRUE[:7])
    with pytest.raises(ValueError, match="depth_sign"):
        lfsim.Homography(M_TRUE, depth_sign=0)
