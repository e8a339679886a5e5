"""vertex_faces measures its faces in blocks (memory); the block size changes no number."""

import numpy as np
import pytest

import granet as gn
import granet.network._nav_faces as nf
import granet.network._navigation as nav


@pytest.mark.parametrize("dim", [2, 3])
def test_face_measures_do_not_depend_on_the_block_size(dim, monkeypatch):
    calls = []
    measure = nf.vertex_faces

    def keep(*args):
        calls.append(args)
        return measure(*args)
    monkeypatch.setattr(nav, "vertex_faces", keep)
    pk, K = gn.generate.deposition(1500 if dim == 2 else 700, dim=dim, radii=(0.7, 1.2), seed=2,
                                   progress=False)
    gn.navigation_map(pk, contacts=K, progress=False)
    assert calls   # unequal radii: the curved faces are measured by their vertices
    for args in calls:
        monkeypatch.setattr(nf, "FACE_BLOCK", 1 << 40)   # one block
        whole = measure(*args)
        assert np.isfinite(whole).mean() > 0.9 and (whole[np.isfinite(whole)] >= 0).all()
        for block in (1, 5, 300):   # one face a block, and blocks cut anywhere
            monkeypatch.setattr(nf, "FACE_BLOCK", block)
            assert np.array_equal(measure(*args), whole), block   # bit for bit
