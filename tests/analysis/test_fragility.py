"""Fragility: exactly zero without perturbation, sensible measures with one."""

import numpy as np
import pytest
from scipy import stats

import granet as gn
import granet.analysis as ga
from granet import InputError


def make(seed, n=600, dim=2):
    return gn.generate.deposition(n, dim=dim, seed=seed, radii=(0.9, 1.1))


@pytest.mark.parametrize("rule", ["uniform", "random"])
@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_unperturbed_fragility_is_exactly_zero(rule):
    pk, K = make(1)
    a = ga.fragility_state(pk, K, rule=rule, seed=4)
    b = ga.fragility_state(pk, K, rule=rule, seed=4)  # recomputed from scratch
    for x, y in ((a, a), (a, b)):
        r = ga.fragility(x, y).iloc[0]
        assert r.layer_change == 0.0 and r.jaccard_strong == 1.0 and r.weight_l1 == 0.0
        assert r.only_a == 0 and r.only_b == 0
    per, summ = ga.fragility_experiment(make, ga.perturbation("tilt", degrees=0.0), seeds=[0, 1],
                                        rule=rule)
    assert summ["mean"].tolist() == [0.0, 1.0, 0.0]
    assert (per.layer_change == 0).all() and (per.weight_l1 == 0).all()


def test_jaccard_and_l1_match_direct_computation():
    pk, K = make(2)
    a = ga.fragility_state(pk, K)
    b = ga.fragility_state(gn.generate.tilt(pk, np.radians(3.0)), K, neighbours=a.neighbours,
                           load_set=a.layering.load_set)
    r = ga.fragility(a, b).iloc[0]

    def strong_set(s):
        T = s.transmission
        return {(int(s.ids[j]), int(s.ids[i]))
                for j, i, st in zip(T.senders, T.supporters, s.strong) if st}

    sa, sb = strong_set(a), strong_set(b)
    assert r.jaccard_strong == pytest.approx(len(sa & sb) / len(sa | sb))
    wa, wb = a.propagation.weights, b.propagation.weights
    assert r.weight_l1 == pytest.approx(np.abs(wb - wa).sum() / wa.sum())
    assert 0 < r.weight_l1 < 0.5 and 0.5 < r.jaccard_strong < 1


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_tilt_response_grows_with_angle():
    per1, s1 = ga.fragility_experiment(make, ga.perturbation("tilt", degrees=1.0), seeds=range(4))
    per5, s5 = ga.fragility_experiment(make, ga.perturbation("tilt", degrees=5.0), seeds=range(4))
    w1 = s1.set_index("measure")
    w5 = s5.set_index("measure")
    assert w5.loc["weight_l1", "mean"] > w1.loc["weight_l1", "mean"] > 0
    assert w5.loc["jaccard_strong", "mean"] < w1.loc["jaccard_strong", "mean"] < 1
    # 95 % t intervals over the 4 seeds: mean ± t(0.975, 3) s / √4, t(0.975, 3) = 3.182446 (tables)
    for m in ("weight_l1", "jaccard_strong", "layer_change"):
        x = per1[m].to_numpy(float)
        half = 3.182446305 * x.std(ddof=1) / 2.0
        assert w1.loc[m, "mean"] == pytest.approx(x.mean(), rel=1e-12)
        assert w1.loc[m, "ci_lo"] == pytest.approx(x.mean() - half, rel=1e-8, abs=1e-12)
        assert w1.loc[m, "ci_hi"] == pytest.approx(x.mean() + half, rel=1e-8, abs=1e-12)
        assert w1.loc[m, "n"] == 4
    assert list(per1.seed) == [0, 1, 2, 3]


def test_removal_changes_concentrate_near_the_site():
    pk, K = make(3, n=1500)
    a = ga.fragility_state(pk, K)
    pert = ga.perturbation("remove")
    pk2, K2, _, site, same = pert(pk, K, None, np.random.default_rng(0))
    assert not same and pk2.n == pk.n - 1
    b = ga.fragility_state(pk2, K2, load_set=np.flatnonzero(np.isin(pk2.ids, a.ids[a.layering.load_set])))
    r = ga.fragility(a, b).iloc[0]
    assert r.only_a == 1 and r.only_b == 0 and r.grains == pk.n - 1
    prof = ga.fragility_profile(a, b, site, bins=5)
    assert prof.grains.sum() == pk.n - 1
    assert prof.weight_change.iloc[0] > prof.weight_change.iloc[-1]


def test_frozen_random_rule_is_a_dirichlet_fixed_per_contact():
    pk, K = make(5, n=3000)
    T = gn.transmission(pk, K, rule=ga.frozen_random_rule(7))
    s = T.supports
    two = np.flatnonzero(s == 2)
    q = T.fractions[T.indptr[two]]
    assert stats.kstest(q, "uniform").pvalue > 0.01  # Dirichlet(1, 1): uniform
    T2 = gn.transmission(pk, K, rule=ga.frozen_random_rule(8))
    assert not np.allclose(T.fractions, T2.fractions)
    # after removing a grain, senders with the same supports keep their fractions
    new, K2 = gn.generate.remove(pk, int(np.flatnonzero(~pk.on_floor)[-50]), K)  # near the top
    T3 = gn.transmission(new, K2, rule=ga.frozen_random_rule(7))
    key = lambda T, pk: {(pk.ids[j], pk.ids[i]): v for j, i, v in zip(T.senders, T.supporters, T.fractions)}  # noqa: E731
    k1, k3 = key(T, pk), key(T3, new)

    def sup(T, pk):
        out = {}
        for j, i in zip(T.senders, T.supporters):
            out.setdefault(pk.ids[j], set()).add(pk.ids[i])
        return out

    s1, s3 = sup(T, pk), sup(T3, new)
    same = [j for j in s3 if s1.get(j) == s3[j]]
    assert len(same) > 0.5 * len(s3)
    assert all(k1[(j, i)] == k3[(j, i)] for j in same for i in s3[j])


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_three_dimensional_and_bad_input():
    per, summ = ga.fragility_experiment(lambda s: make(s, n=800, dim=3),
                                        ga.perturbation("tilt", degrees=1.0), seeds=[0, 1])
    assert len(per) == 2 and summ.n.tolist() == [2, 2, 2]
    with pytest.raises(InputError, match="perturbation"):
        ga.perturbation("shake")
    with pytest.raises(InputError, match="point load"):
        ga.fragility_experiment(make, ga.perturbation("move_load", dx=1.0), seeds=[0])


@pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")
def test_moving_a_point_load():
    per, summ = ga.fragility_experiment(make, ga.perturbation("move_load", dx=5.0), seeds=[0, 1],
                                        load_at=20.0)
    m = summ.set_index("measure")["mean"]
    assert m["layer_change"] > 0 and m["weight_l1"] > 0
