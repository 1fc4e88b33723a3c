# Shared paths for the Python tests. ctest sets PYTHONPATH to the module (build tree or install)
# and MCPC_SOURCE_DIR to the repository.
import os
import pathlib

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("MCPC_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


@pytest.fixture
def motions():
    return SOURCE_DIR / "examples" / "motions"
