"""Paths the ctest case passes in (python/CMakeLists.txt); tests needing one skip without it."""

import os
import subprocess

import pytest


def _env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.skip(f"{name} is not set (the ctest case python_tests sets it)")
    return value


@pytest.fixture
def cli():
    """Runs the lfsim CLI; returns (exit code, stdout, stderr)."""
    path = _env_path("LFSIM_CLI")

    def run(*args):
        # os.environ is the environment pytest started with: not LP_NUM_THREADS as lfsim.run
        # set it in this process (render.threads of metrics.json would then say "user").
        p = subprocess.run([path, *args], capture_output=True, text=True, check=False, env=dict(os.environ))
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture
def scenes_dir():
    return _env_path("LFSIM_SCENES_DIR")


@pytest.fixture
def test_data_dir():
    return _env_path("LFSIM_TEST_DATA_DIR")
