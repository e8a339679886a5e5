"""Measured forces against the scalar rules: exact where a rule is exact, ranked, id-independent."""

import warnings

import numpy as np
import pandas as pd
import pytest

import granet as gn
from lammps_refs import load_reference

PEGS = "tests/data/pegs/Step09_0001_solved_NormWeightedAdjacencyMatrix.dlm"


def _uniform_by_height(pk, K):
    """The uniform rule's weights, computed here from the geometry (dense, independent of granet):
    each grain off the floor shares its weight equally among its contacts lower along down (a
    contact at equal height, as between two grains resting on one row, carries nothing)."""
    n = pk.n
    h = pk.centres @ -pk.down
    Q = np.zeros((n, n))
    floor = np.asarray(pk.on_floor)
    for a, b in K.pairs:
        hi, lo = (a, b) if h[a] > h[b] else (b, a)
        if not floor[hi] and h[hi] - h[lo] > 1e-9 * pk.radii.mean():
            Q[hi, lo] = 1.0
    s = Q.sum(axis=1)
    Q[s > 0] /= s[s > 0, None]
    return np.linalg.solve(np.eye(n) - Q.T, pk.weights), Q


def _forces_from(pk, K, Q, w):
    """A force table whose downward pushes are w_j Q_ji along each contact's line of centres, and
    whose floor grains push their whole weight into the floor."""
    ids = np.asarray(pk.ids)
    rows = []
    for a, b in K.pairs:     # one row per contact: the force by a on b
        nv = pk.displacement(np.array([a]), np.array([b]))[0]
        nv = nv / np.linalg.norm(nv)
        f = (w[a] * Q[a, b] - w[b] * Q[b, a]) / (nv @ pk.down) * nv if Q[a, b] or Q[b, a] else 0 * nv
        rows.append((ids[a], ids[b], "", *f))
    for j in np.flatnonzero(pk.on_floor):
        rows.append((ids[j], -1, "floor", *(w[j] * pk.down)))
    return pd.DataFrame(rows, columns=["i", "j", "wall", "fx", "fy"])


@pytest.fixture(scope="module")
def deposit():
    pk, K = gn.generate.deposition(120, seed=4)
    return pk, K


def test_forces_made_by_the_uniform_rule_give_r_one_and_no_error(deposit):
    pk, K = deposit
    w, Q = _uniform_by_height(pk, K)
    F = _forces_from(pk, K, Q, w)
    L = gn.analysis.model_loads(pk, K, rules=("uniform", "balance"), forces=F)
    np.testing.assert_allclose(L["measured"], w, rtol=1e-12)
    np.testing.assert_allclose(L["uniform"], w, rtol=1e-12)
    t = gn.analysis.model_vs_measured(pk, K, loads=L).set_index("rule")
    assert t.loc["uniform", "pearson_r"] == pytest.approx(1.0, abs=1e-12)
    assert t.loc["uniform", "spearman_r"] > 0.9999   # equal weights tie only up to rounding
    assert t.loc["uniform", "median_rel_error"] < 1e-12 and t.loc["uniform", "p90_rel_error"] < 1e-12
    assert t.loc["uniform", "rank"] == 1 and t.loc["measured", "rank"] == 0
    # all the weight reaches the floor in both (a deposition: every grain rests on something)
    floor = w[np.asarray(pk.on_floor)].sum() / pk.weights.sum()
    assert t.loc["measured", "floor_fraction"] == pytest.approx(floor, rel=1e-12)
    assert t.loc["uniform", "floor_fraction"] == pytest.approx(floor, rel=1e-12)
    assert list(gn.analysis.model_vs_measured(pk, K, loads=L).columns[:8]) == [
        "rule", "kind", "rank", "pearson_r", "spearman_r", "median_rel_error", "p90_rel_error",
        "floor_fraction"]
    lay = gn.analysis.model_vs_measured_layers(pk, K, loads=L)
    u = lay[lay.rule == "uniform"]
    assert np.allclose(u["ratio"], 1.0, rtol=1e-12) and (u["median_rel_error"] < 1e-12).all()
    assert u["n"].sum() == pk.n


@pytest.mark.parametrize("rule", ["balance", "uniform"])
def test_the_generating_rule_ranks_first(deposit, rule):
    pk, K = deposit
    T = gn.transmission(pk, K, rule=rule)
    w = gn.propagate(T).weights
    Q = T.matrix.toarray()
    F = _forces_from(pk, K, Q, w)
    t = gn.analysis.model_vs_measured(pk, K, forces=F, n_draws=10)
    models = t[t.kind != "measurement"]
    assert models["rule"].iloc[0] == rule
    assert models["median_rel_error"].iloc[0] < 1e-12
    assert models["median_rel_error"].iloc[1] > 0.01
    rnd = t.set_index("rule").loc["random"]
    assert rnd["n_draws"] == 10 and rnd["spread"] > 0


def test_solutions_join_as_vector_rows(deposit):
    pk, K = deposit
    F = gn.forces.solve(pk, K, mu=0.5)
    t = gn.analysis.model_vs_measured(pk, K, rules=("uniform",), forces=F, solutions={"solved": F})
    s = t.set_index("rule").loc["solved"]
    # the measured network itself as a "solution": exact
    assert s["kind"] == "vector" and s["median_rel_error"] == 0 and s["pearson_r"] == pytest.approx(1)
    # a balanced network: the walls carry the whole weight
    assert t.set_index("rule").loc["measured", "floor_fraction"] == pytest.approx(1, abs=1e-8)


def _relabelled(ref, seed, reorder):
    g = np.random.default_rng(seed)
    grains, table = ref.grains.copy(), ref.table.copy()
    new = dict(zip(grains["id"], g.permutation(10 * len(grains))[: len(grains)] + 1))
    grains["id"] = grains["id"].map(new)
    grains.attrs = ref.grains.attrs
    table["i"] = table["i"].map(new)
    table["j"] = table["j"].map(lambda v: new.get(v, v))
    if reorder:
        grains = grains.iloc[g.permutation(len(grains))].reset_index(drop=True)
        grains.attrs = ref.grains.attrs
        table = table.iloc[g.permutation(len(table))].reset_index(drop=True)
    pk, K, _ = gn.io.from_tables(grains, table)
    return pk, K, new


@pytest.fixture(scope="module")
def friction2d():
    ref = load_reference("2d")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        L = gn.analysis.model_loads(ref.packing, ref.contacts, n_draws=8)
    return ref, L


def test_lammps_friction_frame_gives_sensible_values(friction2d):
    ref, L = friction2d
    t = gn.analysis.model_vs_measured(ref.packing, ref.contacts, loads=L).set_index("rule")
    assert list(t.index) [0] == "measured" and set(t.index) == {"measured", "uniform", "random", "balance"}
    assert (t["n_grains"] == ref.packing.n).all()
    # the DEM is static: the wall carries the weight up to its residual
    resid = np.abs(ref.imbalance[:, -1]).sum() / ref.packing.weights.sum()
    assert abs(t.loc["measured", "floor_fraction"] - 1) <= resid + 1e-9
    models = t.drop(index="measured")
    assert models["pearson_r"].between(0.3, 1).all() and models["median_rel_error"].between(0, 1).all()
    assert (models["p90_rel_error"] >= models["median_rel_error"]).all()
    # geometric sharing (balance) beats equal sharing on a frictional pile (measured: r 0.79 vs 0.66)
    assert t.loc["balance", "rank"] < t.loc["uniform", "rank"]
    assert L["wedged"].sum() > 0 and not L["near_wall"].any()   # periodic sides


def test_lammps_frame_with_permuted_ids_gives_the_same_table(friction2d):
    ref, L = friction2d
    t = gn.analysis.model_vs_measured(ref.packing, ref.contacts, loads=L)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        pk, K, _ = _relabelled(ref, 1, reorder=False)
        same = gn.analysis.model_vs_measured(pk, K, n_draws=8)
        pk, K, new = _relabelled(ref, 2, reorder=True)
        L2 = gn.analysis.model_loads(pk, K, n_draws=8)
    pd.testing.assert_frame_equal(same, t)
    # rows reordered: the deterministic rules agree grain by grain; the random draws differ
    back = L2.set_index("id").loc[[new[v] for v in L["id"]]]
    for c in ("measured", "uniform", "balance", "wedged", "arch", "floor"):
        np.testing.assert_allclose(back[c].to_numpy(float), L[c].to_numpy(float), rtol=1e-9)
    t2 = gn.analysis.model_vs_measured(pk, K, loads=L2).set_index("rule")
    t1 = t.set_index("rule")
    assert t2.loc["random", "pearson_r"] == pytest.approx(t1.loc["random", "pearson_r"], abs=0.03)


def test_gravity_evidence_tells_a_pile_from_a_flat_experiment(friction2d):
    ref, _ = friction2d
    assert gn.analysis.gravity_evidence(ref.packing, ref.contacts) == 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        from granet.cli._inputs import read_packing

        pk, K, f, _ = read_packing([PEGS], down=np.array([0.0, 1.0]))
    assert gn.analysis.gravity_evidence(pk, K, f) < 0.75


def test_unsupported_wedged_grains_are_not_blamed_on_the_floor(friction2d):
    ref, _ = friction2d
    with pytest.warns(gn.GranetWarning, match="wedged") as rec:
        gn.propagate(gn.transmission(ref.packing, ref.contacts))
    assert "wrong floor" not in str(rec[0].message)
    bare = ref.packing.replace(on_floor=np.zeros(ref.packing.n, bool))
    with pytest.warns(gn.GranetWarning, match="wrong floor"):
        gn.propagate(gn.transmission(bare, ref.contacts))


def test_bad_forces_are_refused(deposit):
    pk, K = deposit
    with pytest.raises(gn.InputError, match="carry no forces"):
        gn.analysis.model_vs_measured(pk, K)
    with pytest.raises(gn.InputError, match="shape"):
        gn.analysis.model_vs_measured(pk, K, forces=np.zeros((3, 2)))
    with pytest.raises(gn.InputError, match="loads"):
        gn.analysis.model_vs_measured(pk, K, loads=pd.DataFrame())


def test_error_figures_show_the_medians_by_kind_of_grain(friction2d):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    ref, L = friction2d
    ax = Figure().add_subplot()
    gn.plot.model_error_by_flag(L, rules=["balance"], ax=ax)
    e = np.abs(L["rel_balance"].to_numpy())
    wedged, floor = L["wedged"].to_numpy(), L["floor"].to_numpy()
    bulk = ~(L["near_wall"] | L["arch"] | L["wedged"] | L["floor"]).to_numpy()
    heights = [p.get_height() for p in ax.patches]
    assert heights[0] == pytest.approx(np.median(e[bulk]))
    assert heights[3] == pytest.approx(np.median(e[wedged]))
    assert heights[4] == pytest.approx(np.median(e[floor]))
    ax = gn.plot.model_errors(ref.packing, L, "uniform", ax=Figure().add_subplot())
    assert len(ax.collections) == 1
    with pytest.raises(gn.InputError, match="no rule"):
        gn.plot.model_errors(ref.packing, L, "nonsense", ax=Figure().add_subplot())


def test_two_stacked_grains():
    """Grain 1 rests on grain 0 on the floor: W = (2, 1) by hand; the force rows all point up
    (by 0 on 1), so no row pushes down from its first grain (an empty sum stays a float)."""
    pk = gn.Packing([[0.0, 1.0], [0.0, 3.0]], 1.0, weights=[1.0, 1.0])
    K = gn.contacts(pk)
    with warnings.catch_warnings():
        warnings.simplefilter("error", gn.GranetWarning)   # all the weight reaches the floor
        L = gn.analysis.model_loads(pk, K, rules=("uniform", "balance"), forces=np.array([[0.0, 1.0]]))
    np.testing.assert_allclose(L["measured"], [2.0, 1.0])
    t = gn.analysis.model_vs_measured(pk, K, loads=L).set_index("rule")
    assert (t.loc[["uniform", "balance"], "median_rel_error"] == 0).all()
    assert np.isnan(t.loc["measured", "floor_fraction"])   # no wall forces in the data
    assert t.loc["uniform", "floor_fraction"] == 1.0
