# The module imports from where ctest says it is (the build tree, or an install when
# MCPC_PYTHON_PREFIX is set) and reports the library's version.
import os
import pathlib
import re

import mcpc


def test_version_is_the_projects():
    header = (pathlib.Path(os.environ["MCPC_SOURCE_DIR"]) / "include/mcpc/config/version.hpp").read_text()
    expected = re.search(r'#define MCPC_VERSION_STRING "([0-9.]+)"', header).group(1)
    assert mcpc.__version__ == expected


def test_module_comes_from_the_expected_place():
    prefix = os.environ.get("MCPC_PYTHON_PREFIX")
    if prefix:
        assert pathlib.Path(mcpc.__file__).resolve().is_relative_to(pathlib.Path(prefix).resolve())
