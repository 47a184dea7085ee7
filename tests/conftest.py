"""Session fixtures. The default run (``python -m pytest``) excludes ``@pytest.mark.slow``;
``python -m pytest -m slow`` runs the long validations. A cold-cache measurement:
``TI_OFFLINE_CACHE_FILE_PATH=$(mktemp -d) python -m pytest --durations=40`` (Taichi reads the
variable in this process and in every subprocess a test starts)."""

import os

import numpy as np
import pytest

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")


@pytest.fixture(scope="session", autouse=True)
def taichi_runtime():
    """One CPU/f64 Taichi runtime for the whole session (tests needing their own use a subprocess)."""
    from taichi_sph2 import runtime

    runtime.init(arch="cpu", precision="f64")
    yield


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
