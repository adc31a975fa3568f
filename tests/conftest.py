import os

import numpy as np
import pytest
from click.testing import CliRunner

from envbake.sphere.geometry import latlong_directions
from envbake.io.images import write_image

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(REPO, "data_synthetic")


def direction_coded(d):
    """Colour = direction: 0.5 + 0.5 w, positive and different on every face."""
    return (0.5 + 0.5 * d).astype(np.float32)


def invoke(*args):
    """Invoke the CLI in-process; returns click's Result (exit_code, stdout, stderr)."""
    from envbake.cli.main import cli
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture
def run():
    """invoke, as a fixture."""
    return invoke


@pytest.fixture
def latlong_file(tmp_path):
    """Write a latlong image and return its path: latlong_file(pixels, name)."""
    def _write(pixels, name="env.exr"):
        path = tmp_path / name
        write_image(path, pixels, "float")
        return path
    return _write


@pytest.fixture
def direction_latlong(latlong_file):
    return latlong_file(direction_coded(latlong_directions(256, 128)), "direction.exr")


def nvddsinfo():
    from clients import executable
    return executable("nvddsinfo", "libnvtt-bin")


@pytest.fixture(scope="session")
def ltc64():
    """The default LTC tables, fitted once for the session."""
    import envbake
    return envbake.ltc_tables(64)
