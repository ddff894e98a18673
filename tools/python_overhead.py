#!/usr/bin/env python3
"""What driving the loop from Python costs (docs/performance.md, "Python").

1. A whole run: the same scene, seed and duration (a) by `lfsim run` (its metrics.json
   wall_seconds: world, renderer and loop, without calibration and output files) and (b) by
   lfsim.Simulation stepped from Python with the built-in detector and controller (reset()
   to the last step(), the same span). Target: (b) within 10 % of (a).
2. Per step: a short run stepped from Python; each step()'s wall time less the time the
   C++ stage timers (physics, render, camera, vision, control) counted inside it is what
   one step() adds: the call, the GIL round trip, the observation (image view, labels,
   truth) and the loop's own bookkeeping. Target <= 20 us. The oracle source and a small
   image keep the frames cheap.

Each measurement is repeated, the two sides interleaved, and the minimum kept (the run
least disturbed by other processes).

    PYTHONPATH=build/python /usr/bin/python3 tools/python_overhead.py --cli build/tools/lfsim
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import lfsim


def stepped_wall(scene, seed, duration, detector="refined"):
    sim = lfsim.Simulation(scene, seed=seed, duration=duration, detector=detector)
    t0 = time.perf_counter()
    frames = 0
    obs = sim.reset()
    while obs is not None:
        frames += 1
        obs = sim.step()
    return time.perf_counter() - t0, frames, sim


def cli_wall(cli, scene_path, sets, seed, duration):
    with tempfile.TemporaryDirectory() as out:
        args = [cli, "run", scene_path, "--set", f"seed={seed}", "--duration", str(duration), "--out", out]
        for s in sets:
            args += ["--set", s]
        p = subprocess.run(args, capture_output=True, text=True, check=False, env=dict(os.environ))
        if p.returncode not in (0, 1):
            sys.exit(f"python_overhead: {' '.join(args)} failed: {p.stderr.strip()}")
        with open(os.path.join(out, "metrics.json")) as f:
            m = json.load(f)
    return m["wall_seconds"], m["frames"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", required=True, help="the lfsim executable")
    ap.add_argument("--scene", default="scenes/default.yaml")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--duration", type=float, default=5.0, help="s, the whole-run comparison")
    ap.add_argument("--step-duration", type=float, default=10.0, help="s, the per-step comparison")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    sets = [f"camera.width={a.width}", f"camera.height={a.height}"]
    scene = lfsim.Scene.load(a.scene, overrides={"camera.width": a.width, "camera.height": a.height})
    cli_times, py_times = [], []
    for _ in range(a.repeats):
        w, n_cli = cli_wall(a.cli, a.scene, sets, a.seed, a.duration)
        cli_times.append(w)
        w, n_py, _ = stepped_wall(scene, a.seed, a.duration)
        py_times.append(w)
    if n_cli != n_py:
        sys.exit(f"python_overhead: lfsim run took {n_cli} frames, the stepped run {n_py}")
    c, p = min(cli_times), min(py_times)
    print(f"whole run, {a.scene} {a.width}x{a.height}, {a.duration:g} s, {n_py} frames, refined detector:")
    print(f"  lfsim run          {c:.3f} s  (runs: {', '.join(f'{t:.3f}' for t in cli_times)})")
    print(f"  Python step loop   {p:.3f} s  (runs: {', '.join(f'{t:.3f}' for t in py_times)})")
    print(f"  ratio {p / c:.3f}  (target <= 1.10)")

    small = lfsim.Scene.load(a.scene, overrides={"camera.width": 64, "camera.height": 48,
                                                 "controller.source": "oracle"})
    per_step, per_frame = [], []
    for _ in range(max(a.repeats, 5)):
        sim = lfsim.Simulation(small, seed=a.seed, duration=a.step_duration)
        sim.reset()
        before = sum(sim.result()["stage_seconds"].values())
        steps = 0
        t0 = time.perf_counter()
        while sim.step() is not None:
            steps += 1
        wall = time.perf_counter() - t0
        inside = sum(sim.result()["stage_seconds"].values()) - before
        per_step.append((wall - inside) / steps)
        per_frame.append(wall / steps)
    print(f"per step, 64x48, oracle source, {a.step_duration:g} s, {steps} steps:")
    print(f"  step() wall        {1e6 * min(per_frame):.1f} us  (min of {len(per_frame)} runs)")
    print(f"  outside the loop's stages {1e6 * min(per_step):.1f} us/step  (runs: "
          f"{', '.join(f'{1e6 * t:.1f}' for t in per_step)}; target <= 20)")
    print("  (the wall time of step() less the C++ stage timers' physics, render, camera, vision and")
    print("   control time: the call, the GIL round trip, the observation dict and image view, and the")
    print("   loop's own bookkeeping, which lfsim run has too: an upper bound on what step() adds)")

    # The bare call: step() on a finished run returns None without entering the loop.
    n = 100000
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    print(f"  step() on a finished run (the call alone) {1e6 * (time.perf_counter() - t0) / n:.2f} us")


if __name__ == "__main__":
    main()
