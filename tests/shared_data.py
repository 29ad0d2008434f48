"""../shared (real records, hazard tables) is not part of the repository: where the Python tests
find it, and what they do without it (tests/shared_data.h does the same for the C++ tests).

The folder is the build's VIDA_SHARED_DIR (a CMake cache variable, SOURCE/../shared unless set),
which ctest passes in the environment. A test that needs it skips on a clone without it, with a
one-line reason and exit code 77 (the tests' SKIP_RETURN_CODE), but fails in CI (the CI variable
set, CI=false and CI=0 aside): there a skip would silently drop the only checks against real
data."""
import os
import sys


def shared_dir(src):
    """VIDA_SHARED_DIR from the environment, else SOURCE/../shared."""
    return os.path.abspath(os.environ.get("VIDA_SHARED_DIR") or os.path.join(src, "..", "shared"))


def in_ci():
    return os.environ.get("CI", "") not in ("", "false", "0")


def missing_reason(path, what):
    """Why a test cannot run without `path`, or None when it is there."""
    if os.path.exists(path):
        return None
    return f"{path} is absent (VIDA_SHARED_DIR, ../shared beside the source tree): {what}"


def require(path, what):
    """Returns when `path` exists; else exits 77 with the reason (skipped), or 1 in CI."""
    reason = missing_reason(path, what)
    if reason is None:
        return
    if in_ci():
        print(f"FAIL: {reason}, and CI is set: a skipped check is a missing check")
        sys.exit(1)
    print(f"SKIP: {reason}")
    sys.exit(77)


def pytest_require(path, what):
    """The same inside a pytest test: pytest.skip with the reason, or pytest.fail in CI."""
    import pytest
    reason = missing_reason(path, what)
    if reason is None:
        return
    if in_ci():
        pytest.fail(f"{reason}, and CI is set: a skipped check is a missing check")
    pytest.skip(reason)
