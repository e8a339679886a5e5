import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import granet as gn
from builders import random_packing

METHODS = ["topological", "sparse", "layers"]


def reference_weights(n, src, dst, q, b):
    """Independent reference: fixed-point iteration w <- b + Qᵀ w (exact after depth steps)."""
    w = np.array(b, float)
    for _ in range(n + 1):
        new = b + np.bincount(dst, weights=q * w[src], minlength=n)
        if np.array_equal(new, w):
            break
        w = new
    return w


@pytest.mark.parametrize("method", METHODS)
def test_pyramid_by_hand(pyramid, method):
    res = gn.propagate(gn.transmission(pyramid, gn.contacts(pyramid)), method=method)
    a = np.pi
    np.testing.assert_allclose(res.weights, [1.5 * a, 1.5 * a, a])
    np.testing.assert_allclose(res.floor, [1.5 * a, 1.5 * a, 0])
    assert res.unsupported.sum() == 0


@pytest.mark.parametrize("method", METHODS)
def test_stacked_column(method):
    n = 7
    x = np.column_stack([np.zeros(n), 1.0 + 2.0 * np.arange(n)])
    pk = gn.Packing(x, 1.0, weights=1.0)
    res = gn.propagate(gn.transmission(pk, gn.contacts(pk)), method=method)
    np.testing.assert_allclose(res.weights, n - np.arange(n))
    assert res.floor.tolist() == [n] + [0] * (n - 1)


@pytest.mark.parametrize("method", METHODS)
def test_arch_by_hand(method):
    # floor grains a, b; arch sides c (on a), d (on b); keystone e on c and d;
    # f sits on the floor under the arch and carries nothing but itself.
    x = [[0, 0.5], [4, 0.5], [0.6, 1.3], [3.4, 1.3], [2, 2.0], [2, 0.5]]
    pk = gn.Packing(x, 0.5, weights=1.0, on_floor=[1, 1, 0, 0, 0, 1])
    K = gn.Contacts(6, [[0, 2], [1, 3], [2, 4], [3, 4]])
    res = gn.propagate(gn.transmission(pk, K), method=method)
    np.testing.assert_allclose(res.weights, [2.5, 2.5, 1.5, 1.5, 1.0, 1.0])
    np.testing.assert_allclose(res.floor, [2.5, 2.5, 0, 0, 0, 1.0])


def test_unsupported_sink_is_reported_not_dropped():
    # grain 2 rests on grain 1 which hangs in the air (no support, not on floor)
    T = gn.Transmission.from_arrays(3, [2], [1], [1.0], on_floor=[True, False, False])
    with pytest.warns(gn.GranetWarning, match=r"66\.7% of the applied weight ends unsupported, at 1 "):
        res = gn.propagate(T)
    assert res.unsupported.tolist() == [0, 2.0, 0]
    assert res.floor.tolist() == [1.0, 0, 0]
    assert res.floor.sum() + res.unsupported.sum() == res.total


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("rule", ["uniform", "random", "balance"])
@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_conservation_and_solver_agreement(dim, rule):
    pk = random_packing(500 if dim == 2 else 400, dim=dim, seed=11)
    T = gn.transmission(pk, gn.contacts(pk), rule=rule, seed=3)
    res = {m: gn.propagate(T, method=m) for m in METHODS}
    for m, r in res.items():
        assert abs(r.floor.sum() + r.unsupported.sum() - pk.weights.sum()) <= 1e-12 * pk.weights.sum()
    w = res["topological"].weights
    for m in ("sparse", "layers"):
        np.testing.assert_allclose(res[m].weights, w, rtol=1e-10, atol=0)
    ref = reference_weights(pk.n, T.senders, T.supporters, T.fractions, pk.weights)
    np.testing.assert_allclose(w, ref, rtol=1e-12)


@st.composite
def random_dags(draw):
    n = draw(st.integers(1, 40))
    seed = draw(st.integers(0, 2**31))
    g = np.random.default_rng(seed)
    rank = g.permutation(n)  # edges go from higher rank to lower rank: acyclic
    m = draw(st.integers(0, 4 * n))
    a, b = g.integers(0, n, m), g.integers(0, n, m)
    keep = rank[a] > rank[b]
    src, dst = a[keep], b[keep]
    key = np.unique(src * n + dst)
    src, dst = key // n, key % n
    raw = g.random(src.size) + draw(st.floats(0.0, 1.0))
    tot = np.bincount(src, raw, minlength=n)
    q = raw / tot[src]
    sinks = np.bincount(src, minlength=n) == 0
    floor = sinks & (g.random(n) < 0.7)
    w0 = g.exponential(1.0, n) * draw(st.floats(0.0, 100.0))
    load = np.where(g.random(n) < 0.2, g.exponential(5.0, n), 0.0)
    return n, src, dst, q, floor, w0, load


@pytest.mark.filterwarnings(  # their sinks off the floor hold weight; the test checks the sums
    r"ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
@settings(max_examples=150, deadline=None)
@given(random_dags())
def test_random_dags_conserve_and_solvers_agree(dag):
    n, src, dst, q, floor, w0, load = dag
    T = gn.Transmission.from_arrays(n, src, dst, q, w0=w0, on_floor=floor)
    out = {m: gn.propagate(T, load=load, method=m) for m in METHODS}
    total = w0.sum() + load.sum()
    ref = reference_weights(n, T.senders, T.supporters, T.fractions, w0 + load)
    for r in out.values():
        assert abs(r.floor.sum() + r.unsupported.sum() - total) <= 1e-12 * max(total, 1e-300)
        np.testing.assert_allclose(r.weights, ref, rtol=1e-10, atol=1e-12 * max(total, 1))
    # every grain carries at least its own weight and load
    assert np.all(out["topological"].weights >= w0 + load - 1e-12 * max(total, 1))


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_repeated_propagation_with_new_loads_reuses_plan():
    pk = random_packing(300, seed=2)
    T = gn.transmission(pk, gn.contacts(pk))
    r1 = gn.propagate(T)
    plan = T._plan
    assert plan is not None  # the first solve built and cached the plan ...
    load = gn.weights.pressure(pk, total=50.0)
    r2 = gn.propagate(T, load=load)
    assert T._plan is plan  # ... and the second reused it
    assert r2.total == pytest.approx(pk.weights.sum() + 50.0)
    # linearity: the load's response adds to the weight's response
    r3 = gn.propagate(T, w0=np.zeros(pk.n), load=load)
    np.testing.assert_allclose(r2.weights, r1.weights + r3.weights, rtol=1e-12)


def test_loads():
    x = np.column_stack([np.arange(5) * 2.0, np.ones(5)])
    pk = gn.Packing(x, 1.0, box=[10.0])
    p = gn.weights.pressure(pk, total=10.0)
    np.testing.assert_allclose(p, 2.0, rtol=0.05)
    assert p.sum() == pytest.approx(10.0)
    pt = gn.weights.point_load(pk, 4.2, total=3.0)
    assert pt.tolist() == [0, 0, 3.0, 0, 0]
    s = gn.weights.strip_load(pk, (3.5, 6.5), total=1.0)
    # the strip [3.5, 6.5] covers 1.5 of grain 2's exposed width [3, 5] and 1.5 of grain 3's
    np.testing.assert_allclose(s, [0.0, 0.0, 0.5, 0.5, 0.0], rtol=1e-12)
    with pytest.raises(gn.InputError):
        gn.weights.point_load(pk, [1.0, 2.0])


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_nonlinear_rule_matches_realised_linear_solution():
    pk = random_packing(400, seed=8)
    K = gn.contacts(pk)

    def heavier_to_lower(j, i, wj, pk):
        # fractions depend on the sender's weight: heavy grains favour the lower support
        return 1.0 + wj / (1.0 + wj) * (pk.height[j] - pk.height[i])

    T = gn.transmission(pk, K, rule=heavier_to_lower, nonlinear=True)
    res = gn.propagate(T)
    assert abs(res.floor.sum() + res.unsupported.sum() - pk.weights.sum()) <= 1e-12 * pk.weights.sum()
    R = res.transmission
    # the realised fractions are the rule's values at the final weights, normalised
    v = heavier_to_lower(R.senders, R.supporters, res.weights[R.senders], pk)
    tot = np.bincount(R.senders, v, minlength=pk.n)
    np.testing.assert_allclose(R.fractions, v / tot[R.senders], rtol=1e-12)
    # and solving the realised linear system gives the same weights
    np.testing.assert_allclose(gn.propagate(R, method="sparse").weights, res.weights, rtol=1e-10)
    with pytest.raises(gn.InputError, match="non-linear"):
        gn.propagate(T, method="sparse")


@pytest.mark.filterwarnings(r"ignore:\d+ pairs of grains overlap:granet.GranetWarning")
@pytest.mark.filterwarnings("ignore:[0-9.]+% of the applied weight ends unsupported:granet.GranetWarning")
def test_nonlinear_linear_callable_equals_uniform():
    pk = random_packing(300, seed=9)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K, rule=lambda j, i, w, pk: np.ones(j.size), nonlinear=True)
    U = gn.transmission(pk, K)
    np.testing.assert_allclose(gn.propagate(T).weights, gn.propagate(U).weights, rtol=1e-12)


def test_bad_rows_warn_instead_of_silently_losing_weight():
    T = gn.Transmission.from_arrays(2, [0], [1], [0.5])
    with pytest.warns(gn.GranetWarning, match="do not sum to 1"):
        gn.propagate(T)


def test_result_tables(pyramid):
    res = gn.propagate(gn.transmission(pyramid, gn.contacts(pyramid)))
    g = res.grains()
    assert list(g.columns) == ["grain", "id", "w0", "load", "weight", "floor", "unsupported"]
    e = res.edges()
    np.testing.assert_allclose(e["force"], [np.pi / 2, np.pi / 2])


@pytest.mark.parametrize("kw", [dict(w0=[1.0, 2.0]), dict(load=np.ones((3, 2))), dict(w0=[np.nan, 1, 1])])
def test_bad_weights_and_loads_are_named(pyramid, kw):
    T = gn.transmission(pyramid, gn.contacts(pyramid))
    with pytest.raises(gn.InputError, match="w0|load"):
        gn.propagate(T, **kw)


def test_bad_radii_shape_is_named():
    with pytest.raises(gn.InputError, match="radii must be a number or have shape"):
        gn.Packing([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]], [1.0, 1.0])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_w0_is_copied_and_checked_in_one_pass(bad):
    # per_grain copies an (N,) array and checks it in the same pass: the copy is new and
    # independent, and a non-finite value is named by its row
    from granet._validate import per_grain

    n = 50
    w = np.linspace(0.5, 3.0, n)
    got = per_grain(w, "w0", n)
    assert np.array_equal(got, w) and not np.shares_memory(got, w)
    w[17] = bad
    with pytest.raises(gn.InputError, match="w0 has a non-finite value at row 17"):
        per_grain(w, "w0", n)
    T = gn.Transmission.from_arrays(n, [], [], [])
    # every way w0 is read: the sweep's (a spare copy made in the same pass), the other
    # methods', and with a load; a bad load is named too
    for kw in ({}, {"method": "sparse"}, {"method": "layers"}, {"load": np.ones(n)}):
        with pytest.raises(gn.InputError, match="w0 has a non-finite value at row 17"):
            gn.propagate(T, w0=w, **kw)
    with pytest.raises(gn.InputError, match="load has a non-finite value at row 17"):
        gn.propagate(T, w0=np.ones(n), load=w)
    same = per_grain(w, "w0", n, finite=False)  # unchecked: copied as it is
    assert np.array_equal(same, w, equal_nan=True) and not np.shares_memory(same, w)
    np.testing.assert_array_equal(per_grain(w[:1], "w0", 3, finite=False), np.full(3, w[0]))
