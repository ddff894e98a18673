"""ctest's entry to the pytest suite: exit 77 (ctest: skipped) when pytest or numpy is missing."""

import importlib.util
import sys

missing = [m for m in ("pytest", "numpy") if importlib.util.find_spec(m) is None]
if missing:
    print("python_tests skipped: " + ", ".join(missing) + " not importable "
          "(Debian: python3-pytest python3-numpy; ./setup.sh installs them)")
    sys.exit(77)

import pytest  # noqa: E402

sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
