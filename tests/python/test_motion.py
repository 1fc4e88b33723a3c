# Motion files through the module: the paper's walk loads with its reference, errors name the
# line and the key.
import numpy as np
import pytest

import mcpc


def test_walk_flat_loads_with_a_forward_reference(motions):
    m = mcpc.load_motion(str(motions / "walk_flat.yaml"))
    assert m.name == "walk_flat"
    assert m.end_time > m.start_time
    ref = m.reference_com(np.array([m.start_time, m.end_time + 1.0]))
    assert ref.shape == (2, 3)
    # Fig. 3: the CoM reference moves forward (x) over the walk and keeps its height.
    assert ref[1, 0] - ref[0, 0] > 0.3
    assert abs(ref[1, 2] - ref[0, 2]) < 1e-9


def test_errors_name_line_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nbogus_key: 1\n")
    with pytest.raises(ValueError, match=r"bad\.yaml:2: bogus_key"):
        mcpc.load_motion(str(bad))
    with pytest.raises(ValueError):
        mcpc.load_motion(str(tmp_path / "missing.yaml"))
