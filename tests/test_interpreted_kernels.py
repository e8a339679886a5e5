"""Kernels run as plain Python on small inputs (granet._jit) give the compiled kernels'
results bit for bit, through the whole pipeline."""

import numpy as np
import pytest

import granet as gn
from granet import _jit


def pipeline(pk, K):
    C = gn.navigation_map(pk, contacts=K, progress=False)
    out = {"C": C.pairs, "surface": gn.top_surface(pk)}
    for rule in ("uniform", "balance"):
        T = gn.transmission(pk, K, rule=rule)
        res = gn.propagate(T)
        lay = gn.layers(C, T)
        out.update({f"{rule}_{k}": v for k, v in {
            "senders": T.senders, "supporters": T.supporters, "q": T.fractions,
            "order": T.topological_order, "w": res.weights, "f": res.forces,
            "layer": lay.layer, "element": lay.element, "edges": lay.element_edges}.items()})
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_pipeline_is_identical_interpreted(dim, monkeypatch):
    pk, K = gn.generate.deposition(300 if dim == 2 else 120, dim=dim, radii=(0.7, 1.0), seed=4)
    monkeypatch.setattr(_jit, "INTERPRET_SECONDS", 0.0)  # every kernel compiled
    ref = pipeline(pk, K)
    monkeypatch.setattr(_jit, "INTERPRET_SECONDS", 1e9)  # every kernel as plain Python
    for k in _jit._kernels:
        if k.budget:
            monkeypatch.setattr(k, "ready", False)
            monkeypatch.setattr(k, "dispatcher", None)
            monkeypatch.setattr(k, "work", 0)
    got = pipeline(pk, K)
    used = {k.py_func.__name__ for k in _jit._kernels if k.work}
    assert {"build_layers", "build_elements", "_sort_edges", "_kahn_levels", "_cast"} <= used
    assert all(k.dispatcher is None for k in _jit._kernels if k.budget)  # nothing compiled
    for key, val in ref.items():
        assert np.array_equal(got[key], val), key  # bit for bit, not allclose
