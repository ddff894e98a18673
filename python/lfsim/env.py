"""A Gymnasium-style environment over lfsim.Simulation (docs/python.md, "FollowEnv").

The agent is the follower's controller: each step it sees the camera image and gives the
command (v m/s, omega rad/s) in force until the next camera frame. The API is Gymnasium's
(reset(seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
truncated, info); action_space, observation_space, metadata, render_mode, close()). When
`gymnasium` is importable the class is a gymnasium.Env with gymnasium's spaces and is
registered as "lfsim/Follow-v0"; otherwise the spaces are the small Box below, which has the
attributes and methods of gymnasium.spaces.Box that environments and checkers use.
"""

import math

import numpy as np

from ._lfsim import Scene, Simulation

try:  # pragma: no cover - gymnasium is optional
    import gymnasium as _gym
except ImportError:  # pragma: no cover
    _gym = None


class Box:
    """A box in R^n, as gymnasium.spaces.Box describes one: low, high, shape, dtype."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low)
        self.shape = tuple(int(n) for n in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        if np.issubdtype(self.dtype, np.integer):
            return self._rng.integers(self.low, self.high, endpoint=True, dtype=self.dtype)
        return self._rng.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype, casting="same_kind")
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    __contains__ = contains

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def _box(low, high, shape, dtype):
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Box(low=low, high=high, shape=shape, dtype=dtype)
    return Box(low, high, shape, dtype)


_Base = _gym.Env if _gym is not None else object


class FollowEnv(_Base):
    """Follow the leader from the camera image.

    observation: the camera image, H x W x 3 uint8, B, G, R (a copy: it stays valid).
    action: float32 [v, omega]: v in [-controller.max_reverse_v, controller.max_v] m/s, omega in
        [-controller.max_omega, controller.max_omega] rad/s; clipped to those bounds. It is in force
        from the current frame's control tick until the next frame.
    reward (per step, at the new frame, from ground truth):
        r = -|rho - rho*| / rho* - |beta - beta*|
        rho: the true range to the identifier centre from the follower's front centre (m),
        beta: its bearing (rad, positive = to the left); rho*, beta*: the scene's
        controller.desired_range_m and desired_bearing_deg. 0 at the goal, -1 per rho* of
        range error and per radian of bearing error.
    terminated: the identifier has been out of view (labels.visible false) for longer than the
        scene's controller.lost_after_s: the leader is lost.
    truncated: the scene's duration is over (the run has no further frame). The observation is
        then the last frame's and the reward 0.
    info: t (s), frame, labels, truth, measurement and detected_px of the built-in measurement
        source (lfsim.Simulation's observation without the image), range_m, bearing_rad.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": None}

    def __init__(self, scene=None, *, duration=None, detector="refined", render_mode=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: allowed None | 'rgb_array'")
        self.scene = scene if scene is not None else Scene.default()
        self.render_mode = render_mode
        self.metadata = dict(FollowEnv.metadata, render_fps=self.scene.camera_rate_hz)
        c = self.scene.controller
        self._desired_range = c["desired_range_m"]
        self._desired_bearing = math.radians(c["desired_bearing_deg"])
        self._lost_after = c["lost_after_s"]
        self.action_space = _box(np.array([-c["max_reverse_v"], -c["max_omega"]], dtype=np.float32),
                                 np.array([c["max_v"], c["max_omega"]], dtype=np.float32), (2,), np.float32)
        self.observation_space = _box(0, 255, (self.scene.camera_height, self.scene.camera_width, 3), np.uint8)
        self._duration = duration
        self._detector = detector
        self._sim = None
        self._obs = None
        self._last_seen = 0.0

    def reset(self, *, seed=None, options=None):
        """Starts a run; `seed` replaces the scene's seed (None: the seed of the last run).
        options: None or {} (no options yet)."""
        if options:
            raise ValueError(f"options: none are known, got {sorted(options)}")
        if _gym is not None:  # pragma: no cover
            super().reset(seed=seed)
        if seed is not None:
            seed = int(seed)
            if seed < 0:
                raise ValueError(f"seed {seed}: allowed >= 0")
        if self._sim is None:
            self._sim = Simulation(self.scene, seed=seed, duration=self._duration, detector=self._detector)
            frame = self._sim.reset()
        else:
            frame = self._sim.reset(seed=seed)
        if frame is None:
            raise ValueError("reset: the run's duration is shorter than one camera frame")
        self._obs = np.array(frame["image"])
        self._last_seen = frame["t"]
        return self._obs, self._info(frame)

    def step(self, action):
        if self._sim is None or self._obs is None:
            raise RuntimeError("FollowEnv.step: call reset() first")
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            a = None
        if a is None or a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action: a finite [v, omega] pair expected, got {action!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        frame = self._sim.step(float(a[0]), float(a[1]))
        if frame is None:
            return self._obs, 0.0, False, True, {"t": None, "frame": None}
        self._obs = np.array(frame["image"])
        info = self._info(frame)
        if frame["labels"]["visible"]:
            self._last_seen = frame["t"]
        terminated = frame["t"] - self._last_seen > self._lost_after
        reward = (-abs(info["range_m"] - self._desired_range) / self._desired_range
                  - abs(info["bearing_rad"] - self._desired_bearing))
        return self._obs, float(reward), bool(terminated), False, info

    def render(self):
        """The current frame as H x W x 3 uint8 R, G, B (Gymnasium's rgb_array), or None."""
        if self.render_mode != "rgb_array" or self._obs is None:
            return None
        return np.ascontiguousarray(self._obs[:, :, ::-1])

    def close(self):
        self._sim = None
        self._obs = None

    @staticmethod
    def _info(frame):
        x, y = frame["truth"]["p_follower"]
        info = {k: v for k, v in frame.items() if k != "image"}
        info["range_m"] = math.hypot(x, y)
        info["bearing_rad"] = math.atan2(-x, y)  # F: X right, Y forward; positive = to the left
        return info


if _gym is not None:  # pragma: no cover
    try:
        _gym.register(id="lfsim/Follow-v0", entry_point="lfsim.env:FollowEnv")
    except Exception:  # already registered in this process
        pass
