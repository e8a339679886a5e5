"""The deposition engine run as plain Python (small re-settles) gives the compiled engine's
packings bit for bit; the choice between the two follows the budget."""

import json
import subprocess
import sys

import numpy as np
import pytest

import granet as gn
from granet.generate import _engine, deposition, displace, insert, remove


@pytest.fixture(scope="module", params=[(2, 1.0), (2, (0.6, 1.0)), (3, 1.0)],
                ids=["2d", "2d-polydisperse", "3d"])
def small_pile(request):
    dim, radii = request.param
    return deposition(400 if dim == 2 else 300, dim=dim, radii=radii, seed=11)


def both_ways(monkeypatch, run):
    """``run()`` with the engine compiled, then with the engine interpreted."""
    monkeypatch.setattr(_engine, "INTERPRET_BUDGET", -1)      # always the compiled kernel
    compiled_result = run()
    monkeypatch.setattr(_engine, "INTERPRET_BUDGET", 10**9)
    monkeypatch.setattr(_engine, "compiled", lambda kernel: False)  # as on a first run
    calls = []
    real = _engine.interpreted
    monkeypatch.setattr(_engine, "interpreted", lambda k: calls.append(k) or real(k))
    interpreted_result = run()
    assert calls, "the interpreted engine was not used"
    return compiled_result, interpreted_result


def same_packing(a, b):
    (pa, Ka), (pb, Kb) = a, b
    assert np.array_equal(pa.centres, pb.centres)  # bit for bit, not allclose
    assert np.array_equal(pa.ids, pb.ids) and np.array_equal(pa.on_floor, pb.on_floor)
    assert np.array_equal(Ka.pairs, Kb.pairs)
    assert np.array_equal(Ka.attrs["sender"], Kb.attrs["sender"])


def test_remove_is_identical_interpreted(small_pile, monkeypatch):
    pk, K = small_pile
    x = np.asarray(pk.centres)
    d = np.linalg.norm(x - 0.5 * (x.min(axis=0) + x.max(axis=0)), axis=1)
    d[np.asarray(pk.on_floor)] = np.inf
    i = int(np.argmin(d))  # the grain the report removes: many grains re-settle
    a, b = both_ways(monkeypatch, lambda: remove(pk, i, K, seed=0))
    moved = np.abs(a[0].centres - np.delete(np.asarray(pk.centres), i, axis=0)).max(axis=1) > 0
    assert moved.sum() >= 20  # a real re-settle (41 to 107 grains in these piles)
    same_packing(a, b)


def test_displace_and_insert_are_identical_interpreted(small_pile, monkeypatch):
    pk, K = small_pile
    a, b = both_ways(monkeypatch, lambda: displace(pk, 4, 0.8, seed=3, K=K)[:2])
    same_packing(a, b)
    a, b = both_ways(monkeypatch, lambda: insert(pk, 0.9, K, seed=5))  # dropped from the top
    assert a[0].n == pk.n + 1
    same_packing(a, b)


def test_settle_auto_interprets_within_the_budget_then_compiles(monkeypatch):
    ran = []
    monkeypatch.setattr(_engine, "settle", lambda *a: ran.append("compiled") or (0, True))
    monkeypatch.setattr(_engine, "interpreted",
                        lambda k: (lambda *a: ran.append("interpreted") or (0, True)))
    monkeypatch.setattr(_engine, "compiled", lambda kernel: False)
    monkeypatch.setattr(_engine, "_interpreted", [0])
    monkeypatch.setattr(_engine, "INTERPRET_BUDGET", 10)
    for m in (4, 6, 1, 3):  # 4 + 6 fit in the budget; then it is spent
        _engine.settle_auto(None, None, None, np.zeros(m, np.int64))
    assert ran == ["interpreted", "interpreted", "compiled", "compiled"]
    monkeypatch.setattr(_engine, "_interpreted", [0])
    monkeypatch.setattr(_engine, "compiled", lambda kernel: True)  # compiled already: use it
    _engine.settle_auto(None, None, None, np.zeros(1, np.int64))
    assert ran[-1] == "compiled"


def test_the_reports_removal_compiles_no_engine_kernel():
    """The fragility step of ``granet analyze`` on the default dataset, in a fresh process:
    the re-settle runs, and no kernel of the engine is compiled."""
    code = (
        "import json, numpy as np, granet as gn\n"
        "from granet import _jit\n"
        "from granet.generate import _engine\n"
        "pk, K = gn.datasets.load()\n"
        "x = np.asarray(pk.centres)\n"
        "d = np.linalg.norm(x - 0.5 * (x.min(axis=0) + x.max(axis=0)), axis=1)\n"
        "d[np.asarray(pk.on_floor)] = np.inf\n"
        "new, K2 = gn.generate.remove(pk, int(np.argmin(d)), K, seed=0)\n"
        "names = [k for k, v in vars(_engine).items() if hasattr(v, 'py_func')]\n"
        "print(json.dumps([new.n, sorted(names), [k for k in names if _jit.compiled(getattr(_engine, k))]]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    n, names, done = json.loads(out.stdout.strip().splitlines()[-1])
    assert n == gn.datasets.info(gn.datasets.DEFAULT)["n_grains"] - 1
    assert "settle" in names and "_descend" in names
    assert done == []
