"""Transmission by value: every check's message (which grain, which value), the defaults of
w0 / on_floor / floor_share, the report tables, the copies (with_w0, with_fractions), the
condensation tables and the graph interop, each against numbers worked out by hand."""

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.transmissions._transmission import TransmissionReport, _id_of, _ranges

T3 = dict(n_grains=3, senders=[0, 0, 1], supporters=[1, 2, 2], fractions=[0.5, 0.5, 1.0])


def line(ids=(10, 20, 30), **kw):
    """Three grains on a vertical line, bottom one on the floor, ids 10, 20, 30 bottom up."""
    x = np.array([[0.0, 0.0], [0.0, 2.0], [0.0, 4.0]])
    return gn.Packing(x, 1.0, ids=list(ids), **kw)


def chain(pk=None, **kw):
    """2 -> 1 -> 0 with fraction 1 (grain 0 on the floor)."""
    return gn.Transmission(3, [2, 1], [1, 0], [1.0, 1.0], packing=pk, **kw)


# -- reprs ------------------------------------------------------------------------------
def named_rule(j, i, w, pk):
    return np.ones(j.size)


def test_reprs_name_size_rule_and_report_counts():
    T = gn.Transmission(**T3)
    assert repr(T) == "<Transmission N=3 edges=3 rule=given>"
    assert repr(T.report) == ("<TransmissionReport undersupported=0 bad_rows=0 balance_failures=0 "
                              "negative_forces=0 cycles=0>")
    T = gn.Transmission(3, [0], [1], None, rule=named_rule, nonlinear=True)
    assert repr(T) == "<Transmission N=3 edges=1 rule=named_rule non-linear>"
    T = gn.Transmission(4, [0, 0, 1], [1, 2, 3], [0.5, 0.3, 1.0], on_floor=[False, False, True, False])
    assert repr(T.report) == ("<TransmissionReport undersupported=1 bad_rows=1 balance_failures=0 "
                              "negative_forces=0 cycles=0>")


def test_report_tables_default_empty_and_ok_ignores_cycles():
    r = TransmissionReport()
    for key, cols in TransmissionReport._empty.items():
        assert list(getattr(r, key).columns) == cols and len(getattr(r, key)) == 0
    assert r.ok
    cyc = pd.DataFrame({"set": [0, 0], "grain": [1, 2], "id": [1, 2]})
    r = TransmissionReport(cycles=cyc)
    assert r.ok and r.cycles is cyc and len(r.bad_rows) == 0
    r = TransmissionReport(negative_forces=pd.DataFrame({"sender": [1], "supporter": [0], "f_down": [-1.0]}))
    assert not r.ok
    assert repr(r) == ("<TransmissionReport undersupported=0 bad_rows=0 balance_failures=0 "
                       "negative_forces=1 cycles=0>")


def test_a_given_report_is_kept_and_filled():
    r = TransmissionReport()
    T = gn.Transmission(3, [1], [0], [0.5], on_floor=[True, False, False], report=r)
    assert T.report is r
    assert r.bad_rows["grain"].tolist() == [1] and r.undersupported["grain"].tolist() == [2]


# -- construction checks ------------------------------------------------------------------
@pytest.mark.parametrize("n, msg", [(2.5, "a whole number, got 2.5"), (-1, ">= 0, got -1"),
                                    ("3", "a whole number, got '3'"), (True, "a whole number, got True")])
def test_a_non_whole_negative_or_bool_n_is_refused(n, msg):
    # (from_arrays once turned True into one grain)
    for make in (gn.Transmission, gn.Transmission.from_arrays):
        with pytest.raises(gn.InputError, match=rf"^n_grains must be {msg}$"):
            make(n, [], [], [])


def test_zero_grains_and_whole_float_n():
    T = gn.Transmission.from_arrays(0, [], [], [])
    assert T.n_grains == 0 and T.depth == 0 and T.report.ok
    T = gn.Transmission.from_arrays(3.0, [1], [0], [1.0])
    assert T.n_grains == 3 and type(T.n_grains) is int
    assert gn.Transmission(0, [], [], []).n_grains == 0


def test_length_messages_give_both_sizes():
    with pytest.raises(gn.InputError, match=r"^senders \(2\) and supporters \(1\) differ in length$"):
        gn.Transmission(3, [0, 1], [2], [0.5, 0.5])
    with pytest.raises(gn.InputError, match=r"^fractions \(1\) and edges \(2\) differ in length$"):
        gn.Transmission(3, [0, 1], [2, 2], [0.5])
    with pytest.raises(gn.InputError, match="fractions are required unless the rule is non-linear"):
        gn.Transmission(3, [0], [1], None)
    T = gn.Transmission(3, [0], [1], None, nonlinear=True)
    assert T.fractions is None and T.nonlinear and T.report.bad_rows.empty


def test_senders_and_supporters_are_checked_against_n():
    with pytest.raises(gn.InputError, match="senders"):
        gn.Transmission(3, [3], [0], [1.0])
    with pytest.raises(gn.InputError, match="supporters"):
        gn.Transmission(3, [0], [-1], [1.0])


def test_the_most_negative_fraction_is_named_with_its_edge():
    with pytest.raises(gn.InputError, match=r"edge grain 1 -> grain 2 is negative \(-0\.5\)"):
        gn.Transmission(3, [0, 1, 2], [1, 2, 0], [-0.1, -0.5, 0.0])
    with pytest.raises(gn.InputError, match=r"edge grain 30 -> grain 10 is negative \(-0\.25\)"):
        gn.Transmission(3, [2, 1], [0, 0], [-0.25, 1.0], packing=line())
    # zero is allowed
    assert gn.Transmission(3, [2, 1], [0, 0], [0.0, 1.0]).fractions.tolist() == [1.0, 0.0]


def test_a_self_loop_is_a_cycle_of_one_grain_named_by_id():
    with pytest.raises(gn.CycleError, match=r"^grain 2 transmits to itself$") as e:
        gn.Transmission(4, [0, 2, 3], [1, 2, 3], [1.0, 1.0, 1.0])
    assert e.value.cycle == [2] and e.value.grains == [2] and type(e.value.cycle[0]) is int
    with pytest.raises(gn.CycleError, match=r"^grain 20 transmits to itself$") as e:
        gn.Transmission(3, [2, 1], [0, 1], [1.0, 1.0], packing=line())
    assert e.value.cycle == [20] and type(e.value.cycle[0]) is int and e.value.grains == [1]
    with pytest.raises(gn.CycleError) as e:
        gn.Transmission(3, [2, 1], [0, 1], [1.0, 1.0], packing=line(ids=("a", "b", "c")))
    assert e.value.cycle == ["b"] and type(e.value.cycle[0]) is str


def test_the_given_contacts_and_rule_are_kept():
    pk = gn.Packing([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0 + np.sqrt(3)]], 1.0)
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    assert T.contacts is K and T.packing is pk and T.rule == "uniform"
    assert chain().contacts is None and chain().rule == "given" and chain().strongly_connected is None


def test_id_of_gives_python_values():
    assert _id_of(None, np.int64(4)) == 4 and type(_id_of(None, np.int64(4))) is int
    v = _id_of(line(), 2)
    assert v == 30 and type(v) is int


def test_packing_size_must_match():
    with pytest.raises(gn.InputError, match=r"^packing has 3 grains, the transmission 4$"):
        gn.Transmission(4, [1], [0], [1.0], packing=line())


def test_w0_defaults_to_the_packing_weights_else_ones():
    pk = line()
    pk2 = gn.Packing(np.asarray(pk.centres), 1.0, weights=[1.0, 2.0, 5.0], ids=[10, 20, 30])
    np.testing.assert_array_equal(chain(pk2).w0, [1.0, 2.0, 5.0])
    np.testing.assert_array_equal(chain().w0, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(chain(pk2, w0=3.0).w0, [3.0, 3.0, 3.0])
    # propagated: w = w0 + everything above
    np.testing.assert_array_equal(gn.propagate(chain(pk2)).weights, [8.0, 7.0, 5.0])


def test_negative_w0_is_refused_with_a_packing_only():
    with pytest.raises(gn.InputError, match=r"^w0 \(proper weight\) of grain 20 must be >= 0, got -2\.0$"):
        chain(line(), w0=[0.0, -2.0, -3.0])
    with pytest.raises(gn.InputError, match=r"^w0 \(proper weight\) of grain 30 must be >= 0, got -3\.0$"):
        chain(line(), w0=[0.0, 0.5, -3.0])
    with pytest.raises(gn.InputError, match=r"^w0 must be a number or have shape \(3,\), got shape \(2,\)$"):
        chain(w0=[1.0, 2.0])
    chain(line(), w0=[1.0, 0.0, 0.0])  # zero is a weight
    T = chain(w0=[1.0, -2.0, 4.0])  # abstract networks may be signed
    np.testing.assert_array_equal(gn.propagate(T).weights, [3.0, 2.0, 4.0])


def test_cycles_option_is_checked():
    with pytest.raises(gn.InputError, match=r"""^cycles must be "raise" or "condense", got 'yes'$"""):
        chain(cycles="yes")
    with pytest.raises(gn.InputError, match="non-linear rule needs a DAG"):
        gn.Transmission(3, [2], [1], None, nonlinear=True, cycles="condense")
    assert chain(cycles="condense").cycles == "condense" and chain().cycles == "raise"


# -- the floor -------------------------------------------------------------------------
def test_on_floor_defaults_to_the_packing_else_grains_without_supports():
    pk = line(on_floor=[True, False, False])
    np.testing.assert_array_equal(chain(pk).on_floor, [True, False, False])
    np.testing.assert_array_equal(gn.Transmission(3, [2], [1], [1.0]).on_floor, [True, True, False])
    np.testing.assert_array_equal(gn.Transmission(3, [2], [1], [1.0]).floor_share, [1.0, 1.0, 0.0])
    # given flags override the packing's
    T = gn.Transmission(3, [2], [1], [1.0], packing=pk, on_floor=[False, False, False])
    np.testing.assert_array_equal(T.on_floor, [False, False, False])
    np.testing.assert_array_equal(T.floor_share, [0.0, 0.0, 0.0])
    assert T.report.undersupported["grain"].tolist() == [0, 1, 2]  # 2D: two supports needed


def test_on_floor_shape_is_checked_with_and_without_floor_share():
    with pytest.raises(gn.InputError, match=r"^on_floor must have shape \(3,\), got \(2,\)$"):
        chain(on_floor=[True, False])
    with pytest.raises(gn.InputError, match=r"^on_floor must have shape \(3,\), got \(2,\)$"):
        chain(on_floor=[True, False], floor_share=[1.0, 0.0, 0.0])


def test_a_bad_floor_flag_is_named_by_grain():
    msg = r"^on_floor of grain 20 must be true/false \(or 1/0, yes/no\), got 2$"
    with pytest.raises(gn.InputError, match=msg):
        chain(line(), on_floor=[1, 2, 0])
    with pytest.raises(gn.InputError, match=msg):
        chain(line(), on_floor=[1, 2, 0], floor_share=[1.0, 0.0, 0.0])


def test_a_floor_grain_with_supports_is_named():
    with pytest.raises(gn.InputError, match=r"^grain 20 rests on the floor but has supports"):
        chain(line(), on_floor=[True, True, False])
    with pytest.raises(gn.InputError, match=r"^grain 1 rests on the floor but has supports"):
        chain(on_floor=[False, True, True])


def test_floor_share_bounds_and_default_flags():
    for bad in (1.5, -0.25):
        with pytest.raises(gn.InputError, match=rf"^floor_share of grain 20 must lie in \[0, 1\], got {bad}$"):
            chain(line(), floor_share=[1.0, bad, 0.0])
        with pytest.raises(gn.InputError, match=rf"^floor_share of grain 30 must lie in \[0, 1\], got {bad}$"):
            chain(line(), floor_share=[0.0, 1.0, bad])
    with pytest.raises(gn.InputError, match=r"^floor_share must be a number or have shape \(3,\)"):
        chain(floor_share=[0.0, 1.0])
    T = chain(floor_share=[1.0, 0.25, 0.0], w0=[1.0, 1.0, 2.0])
    np.testing.assert_array_equal(T.on_floor, [True, True, False])
    np.testing.assert_array_equal(T.floor_share, [1.0, 0.25, 0.0])
    # the row of grain 1 sums to 1, not to 1 - 0.25: reported as a bad row with its sum
    assert T.report.bad_rows["grain"].tolist() == [1]
    np.testing.assert_array_equal(T.report.bad_rows["row_sum"], [1.25])
    T = gn.Transmission(3, [2, 1], [1, 0], [1.0, 0.75], floor_share=[1.0, 0.25, 0.0], w0=[1.0, 1.0, 2.0])
    assert T.report.ok
    res = gn.propagate(T)  # w1 = 1 + 2 = 3, 0.75 of it to grain 0
    np.testing.assert_allclose(res.weights, [1.0 + 2.25, 3.0, 2.0], rtol=1e-15)
    # the bounds 0 and 1 are allowed; given flags are kept with a share
    T = chain(floor_share=[1.0, 0.0, 0.0], on_floor=[True, False, True])
    np.testing.assert_array_equal(T.on_floor, [True, False, True])


# -- validation tables --------------------------------------------------------------------
def test_undersupported_needs_dim_supports_with_heights_along_down():
    # 2D: grain 2 rests on one grain only; heights are -(x . down)
    x = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 3.0]])
    pk = gn.Packing(x, 0.5, ids=[7, 8, 9], on_floor=[True, False, False], down=[0.6, -0.8])
    T = gn.Transmission(3, [1, 1, 2], [0, 2, 1], [0.5, 0.5, 1.0], packing=pk, check=False)
    u = T.report.undersupported
    assert u["grain"].tolist() == [2] and u["id"].tolist() == [9] and u["supports"].tolist() == [1]
    np.testing.assert_allclose(u["height"], [-(2.0 * 0.6 - 3.0 * 0.8)], rtol=1e-15)
    # without a packing one support is enough and heights are unknown
    T = gn.Transmission(3, [1, 2], [0, 1], [1.0, 1.0], on_floor=[False, False, False])
    u = T.report.undersupported
    assert u["grain"].tolist() == [0] and u["id"].tolist() == [0] and u["supports"].tolist() == [0]
    assert np.isnan(u["height"]).all()


def test_3d_grains_need_three_supports():
    x = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.0, 1.5], [1.0, 1.0, 3.0]])
    pk = gn.Packing(x, 0.5, on_floor=[True, True, False, False])
    T = gn.Transmission(4, [2, 2, 3, 3, 3], [0, 1, 0, 1, 2], [0.5, 0.5, 0.2, 0.3, 0.5], packing=pk)
    u = T.report.undersupported
    assert u["grain"].tolist() == [2] and u["supports"].tolist() == [2]
    np.testing.assert_allclose(u["height"], [1.5])


def test_strict_messages_count_and_name_the_first_ids():
    ids = list(range(100, 108))
    x = np.column_stack([np.arange(8.0) * 3, np.full(8, 5.0)])
    pk = gn.Packing(x, 1.0, ids=ids, on_floor=[True] + [False] * 7)
    with pytest.raises(gn.SupportError, match=r"^7 grains not on the floor have fewer supports than "
                                              r"needed, e.g. ids \[101, 102, 103, 104, 105\] "):
        gn.Transmission(8, [], [], [], packing=pk, strict=True)
    T = gn.Transmission(3, [2, 2, 1], [0, 1, 0], [0.5, 0.25, 1.0], on_floor=[True, False, False])
    with pytest.raises(gn.SupportError, match=r"^1 rows of Q do not sum to 1, e.g. grain id 2 sums to 0\.75 "):
        T.check_strict()  # (an int id was once printed as a float, 2.0)
    pk = gn.Packing([[0.0, 0.0], [0.0, 2.0], [1.0, 2.0]], 0.5, ids=["a", "b", "c"], on_floor=[True, False, False])
    with pytest.raises(gn.SupportError, match=r"e.g. grain id 'b' sums to 0\.5 "):
        gn.Transmission(3, [1, 1, 2, 2], [0, 2, 0, 1], [0.25, 0.25, 0.5, 0.5], packing=pk, check=False,
                        strict=True)
    T = gn.Transmission(3, [2, 2, 1], [0, 1, 0], [0.5, 0.5, 1.0], on_floor=[True, False, False], strict=True)
    assert T.report.ok
    # within the row tolerance 1e-9 a row is fine, just outside it is not
    T = gn.Transmission(2, [1], [0], [1 + 5e-10], strict=True)
    with pytest.raises(gn.SupportError, match="sums to 1.000000002"):
        gn.Transmission(2, [1], [0], [1 + 2e-9], strict=True)


def test_scattered_ids_sorted_after_a_copy():
    # a chain through randomly numbered grains (not "local" ids): the copy made before the first
    # sort counts the in-degrees itself; grain n - 1 is the top, which carries nobody
    n = 400
    perm = np.random.default_rng(3).permutation(n)
    perm[[int(np.flatnonzero(perm == n - 1)[0]), n - 1]] = perm[[n - 1, int(np.flatnonzero(perm == n - 1)[0])]]
    T = gn.Transmission(n, perm[1:], perm[:-1], np.ones(n - 1), check=False)
    assert not T._local
    U = T.with_w0(2.0)
    level = np.empty(n, np.int64)
    level[perm] = n - 1 - np.arange(n)
    np.testing.assert_array_equal(U.levels, level)
    np.testing.assert_array_equal(U.topological_order, perm[::-1])
    np.testing.assert_array_equal(T.levels, level)
    w = np.empty(n)
    w[perm] = 2.0 * (n - np.arange(n))
    np.testing.assert_array_equal(gn.propagate(U).weights, w)


def test_check_false_defers_the_cycle_error_to_the_levels():
    T = gn.Transmission(3, [0, 1], [1, 0], [1.0, 1.0], check=False)
    with pytest.raises(gn.CycleError, match=r"oriented cycle through grains \(ids\) \[0, 1\]|\[1, 0\]"):
        T.levels
    with pytest.raises(gn.CycleError, match="pass no weight out"):  # condensed: checked at once
        gn.Transmission(3, [0, 1], [1, 0], [1.0, 1.0], check=False, cycles="condense")


# -- copies ------------------------------------------------------------------------------
def test_with_w0_copies_everything_but_the_weights():
    T = chain(line(), w0=[1.0, 2.0, 3.0])
    U = T.with_w0([0.5, 0.0, 4.0])
    np.testing.assert_array_equal(U.w0, [0.5, 0.0, 4.0])
    np.testing.assert_array_equal(T.w0, [1.0, 2.0, 3.0])
    assert not U.w0.flags.writeable
    np.testing.assert_array_equal(gn.propagate(U).weights, [4.5, 4.0, 4.0])
    np.testing.assert_array_equal(gn.propagate(T).weights, [6.0, 5.0, 3.0])
    assert U.packing is T.packing and U.report is not T.report
    np.testing.assert_array_equal(T.with_w0(2.0).w0, [2.0, 2.0, 2.0])
    with pytest.raises(gn.InputError, match=r"w0 must be a number or have shape \(3,\)"):
        T.with_w0([1.0, 2.0])


def test_with_fractions_replaces_q_matrix_rule_and_bad_rows():
    T = gn.Transmission(3, [2, 2, 1], [1, 0, 0], [0.5, 0.5, 1.0])
    np.testing.assert_array_equal(T.matrix.toarray()[2], [0.5, 0.5, 0.0])
    U = T.with_fractions([1.0, 0.25, 0.5], rule="other")  # edges in canonical order (1,0), (2,0), (2,1)
    np.testing.assert_array_equal(U.matrix.toarray()[2], [0.25, 0.5, 0.0])
    np.testing.assert_array_equal(T.matrix.toarray()[2], [0.5, 0.5, 0.0])
    assert U.rule == "other" and T.rule == "given" and T.with_fractions(T.fractions).rule == "given"
    assert U.report.bad_rows["grain"].tolist() == [2] and T.report.ok
    np.testing.assert_array_equal(U.report.bad_rows["row_sum"], [0.75])
    with pytest.warns(gn.GranetWarning, match="weight is not conserved: .*1 rows of Q do not sum to 1"):
        np.testing.assert_array_equal(gn.propagate(U).weights, [1.0 + 0.25 + 1.5, 1.5, 1.0])
    with pytest.raises(gn.InputError, match=r"^fractions must have one value per edge \(3\), got 2$"):
        T.with_fractions([0.5, 0.5])
    N = gn.Transmission(3, [2], [1], None, rule=named_rule, nonlinear=True)
    L = N.with_fractions([1.0])
    assert not L.nonlinear and L.rule is named_rule and L.matrix[2, 1] == 1.0
    q = np.array([1.0])
    L = N.with_fractions(q)
    q[0] = 7.0  # copied
    assert L.fractions[0] == 1.0


def test_matrix_of_a_nonlinear_transmission_is_refused():
    with pytest.raises(gn.InputError, match="non-linear transmission has no fixed Q"):
        gn.Transmission(3, [2], [1], None, nonlinear=True).matrix


# -- condensation ------------------------------------------------------------------------
def test_ranges_concatenates_aranges():
    assert _ranges([2, 0, 3]).tolist() == [0, 1, 0, 1, 2]
    assert _ranges([1, 1]).tolist() == [0, 0]
    r = _ranges([])
    assert r.dtype == np.int64 and r.size == 0
    assert _ranges(np.array([3])).dtype == np.int64


def test_cycles_table_lists_every_set_by_id():
    # 0 -> {1, 2} -> 3 -> {4, 5, 6} -> floor grain 7
    src = [0, 1, 2, 2, 3, 4, 5, 6, 6]
    dst = [1, 2, 1, 3, 4, 5, 6, 4, 7]
    q = [1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0, 0.5, 0.5]
    pk = gn.Packing(np.column_stack([np.arange(8.0) * 3, 10.0 - np.arange(8.0)]), 1.0,
                    ids=[f"g{k}" for k in range(8)], on_floor=[False] * 7 + [True])
    T = gn.Transmission(8, src, dst, q, packing=pk, cycles="condense", w0=1.0)
    c = T.report.cycles
    sets = np.asarray(T.strongly_connected)
    assert sorted(zip(c["grain"].tolist(), c["id"].tolist())) == [
        (1, "g1"), (2, "g2"), (4, "g4"), (5, "g5"), (6, "g6")]
    a, b = sets[1], sets[4]
    assert a < b and c["set"].tolist() == [a, a, b, b, b]
    assert sets[1] == sets[2] and sets[4] == sets[5] == sets[6]
    assert len(set(sets.tolist())) == 5  # {0}, {1,2}, {3}, {4,5,6}, {7}
    assert T.report.bad_rows.empty
    w = gn.propagate(T).weights
    # w1 = 2 + 0.5 w2, w2 = 1 + w1 -> w1 = 5, w2 = 6; w3 = 1 + 0.5 w2 = 4; w4 = 1 + w3 + 0.5 w6,
    # w5 = 1 + w4, w6 = 1 + w5 -> w4 = 12, w5 = 13, w6 = 14; w7 = 1 + 0.5 w6 = 8
    np.testing.assert_allclose(w, [1, 5, 6, 4, 12, 13, 14, 8], rtol=1e-12)


def test_a_dag_condensed_has_no_cycles_table():
    T = chain(cycles="condense")
    assert len(T.report.cycles) == 0 and list(T.report.cycles.columns) == ["set", "grain", "id"]
    np.testing.assert_array_equal(T.levels, [2, 1, 0])


def test_closed_sets_are_counted_and_named():
    # two closed 2-cycles {0, 1} and {2, 3}, and {4, 5} that leaks to the floor grain 6
    src, dst = [0, 1, 2, 3, 4, 5, 5], [1, 0, 3, 2, 5, 4, 6]
    q = [1.0, 1.0, 1.0, 1.0, 1.0, 0.5, 0.5]
    with pytest.raises(gn.CycleError, match=r"^2 strongly connected sets of grains pass no weight out of "
                                            r"themselves .* e.g. grains \(ids\) \[\d, \d\]: their weights are "
                                            r"undefined$") as e:
        gn.Transmission(7, src, dst, q, cycles="condense", on_floor=[False] * 6 + [True])
    assert sorted(e.value.cycle) in ([0, 1], [2, 3]) and sorted(e.value.grains) == sorted(e.value.cycle)
    # a floor share or any fraction leaving a set opens it; a zero fraction leaving does not
    gn.Transmission(7, src, dst, q, cycles="condense", floor_share=[0.5, 0, 0.5, 0, 0, 0, 1])
    with pytest.raises(gn.CycleError, match="^1 strongly connected sets"):
        gn.Transmission(4, [0, 1, 1], [1, 0, 2], [1.0, 1.0, 0.0], cycles="condense",
                        on_floor=[False, False, True, True])
    T = gn.Transmission(4, [0, 1, 1], [1, 0, 2], [1.0, 0.5, 0.5], cycles="condense",
                        on_floor=[False, False, True, True])
    np.testing.assert_allclose(gn.propagate(T).weights, [3.0, 4.0, 3.0, 1.0])


def test_a_closed_set_names_at_most_20_ids():
    n = 25
    src = list(range(n))
    dst = [(k + 1) % n for k in range(n)]
    with pytest.raises(gn.CycleError) as e:
        gn.Transmission(n, src, dst, [1.0] * n, cycles="condense")
    assert len(e.value.cycle) == 20 and len(e.value.grains) == 25 and set(e.value.cycle) < set(range(n))


def test_an_oriented_cycle_names_the_ids_of_the_packing():
    with pytest.raises(gn.CycleError, match=r"through grains \(ids\) \[(20, 30|30, 20)\]") as e:
        gn.Transmission(3, [1, 2], [2, 1], [1.0, 1.0], packing=line())
    assert sorted(e.value.cycle) == [20, 30] and all(type(v) is int for v in e.value.cycle)
    assert sorted(e.value.grains) == [1, 2]


# -- interop --------------------------------------------------------------------------------
def test_receive_csr_lists_the_senders_of_each_grain():
    T = gn.Transmission(4, [3, 3, 2, 1], [2, 0, 0, 0], [0.5, 0.5, 1.0, 1.0])
    ptr, snd = T.receive_csr()
    assert np.asarray(ptr).tolist() == [0, 3, 3, 4, 4]
    assert sorted(np.asarray(snd)[0:3].tolist()) == [1, 2, 3] and np.asarray(snd)[3] == 3
    assert T.receive_csr() is T.receive_csr()


def test_export_keeps_grains_without_edges():
    T = gn.Transmission(4, [2], [1], [1.0], w0=[1.0, 2.0, 3.0, 4.0])
    h = T.to_igraph()
    assert h.vcount() == 4 and h.vs["w0"] == [1.0, 2.0, 3.0, 4.0]
    assert h.vs["on_floor"] == [True, True, False, True]
    g = T.to_networkx()
    assert g.number_of_nodes() == 4 and g.nodes[3] == {"w0": 4.0, "on_floor": True}


def test_networkx_and_igraph_carry_every_attribute():
    # the transmission's own w0 and floor flags, not the packing's (which are pi r^2 and none
    # on the floor here): the export once let the packing's overwrite them
    pk = line(on_floor=[False, False, False])
    T = chain(pk, w0=[1.0, 2.0, 3.0], on_floor=[True, False, False])
    g = T.to_networkx()
    assert sorted(g.edges(data="q")) == [(1, 0, 1.0), (2, 1, 1.0)]
    assert [g.nodes[k]["w0"] for k in range(3)] == [1.0, 2.0, 3.0]
    assert [g.nodes[k]["on_floor"] for k in range(3)] == [True, False, False]
    assert [g.nodes[k]["id"] for k in range(3)] == [10, 20, 30]
    assert [g.nodes[k]["radius"] for k in range(3)] == [1.0, 1.0, 1.0]
    R = gn.Transmission.from_networkx(g)
    np.testing.assert_array_equal(R.w0, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(R.on_floor, [True, False, False])
    h = T.to_igraph()
    assert h.is_directed() and sorted(h.get_edgelist()) == [(1, 0), (2, 1)]
    assert h.es["q"] == [1.0, 1.0] and h.vs["w0"] == [1.0, 2.0, 3.0]
    assert h.vs["on_floor"] == [True, False, False] and h.vs["id"] == [10, 20, 30]
    np.testing.assert_array_equal(gn.Transmission.from_igraph(h).w0, [1.0, 2.0, 3.0])
    N = gn.Transmission(3, [2], [1], None, nonlinear=True)
    assert list(N.to_networkx().edges(data="q")) == [(2, 1, None)]
    assert "q" not in N.to_igraph().es.attributes()


def test_from_networkx_defaults_and_checks():
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(3))
    g.add_edge(2, 1, q=0.5)
    g.add_edge(2, 0, q=0.5)
    g.nodes[2]["w0"] = 4.0
    g.nodes[0]["on_floor"] = True  # partial flags: ignored, the default (no supports) is used
    T = gn.Transmission.from_networkx(g)
    np.testing.assert_array_equal(T.w0, [1.0, 1.0, 4.0])
    np.testing.assert_array_equal(T.on_floor, [True, True, False])
    assert T.senders.tolist() == [2, 2] and T.supporters.tolist() == [0, 1]
    for k in range(3):
        g.nodes[k]["on_floor"] = k == 0
        g.nodes[k]["mass"] = 2.0 * k
    g.edges[2, 1]["f"] = 0.25
    g.edges[2, 0]["f"] = 0.75
    T = gn.Transmission.from_networkx(g, fraction="f", w0="mass")
    np.testing.assert_array_equal(T.on_floor, [True, False, False])
    np.testing.assert_array_equal(T.w0, [0.0, 2.0, 4.0])
    np.testing.assert_array_equal(T.fractions, [0.75, 0.25])
    assert T.report.undersupported["grain"].tolist() == [1]
    T = gn.Transmission.from_networkx(g, packing=line())
    assert T.packing is not None and T.report.undersupported["id"].tolist() == [20]
    with pytest.raises(gn.InputError, match="every edge needs the attribute 'f'"):
        g.add_edge(1, 0)
        gn.Transmission.from_networkx(g, fraction="f")
    h = nx.DiGraph()
    h.add_nodes_from([0, 2])
    with pytest.raises(gn.InputError, match="integers 0"):
        gn.Transmission.from_networkx(h)


def test_from_igraph_defaults_and_checks():
    import igraph as ig

    g = ig.Graph(n=3, edges=[(2, 1), (2, 0)], directed=True)
    g.es["q"] = [0.5, 0.25]
    T = gn.Transmission.from_igraph(g)
    np.testing.assert_array_equal(T.w0, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(T.on_floor, [True, True, False])
    np.testing.assert_array_equal(T.fractions, [0.25, 0.5])
    g.vs["mass"] = [1.0, 2.0, 3.0]
    g.vs["on_floor"] = [True, False, False]
    g.es["f"] = [0.1, 0.9]
    T = gn.Transmission.from_igraph(g, fraction="f", w0="mass", packing=line())
    np.testing.assert_array_equal(T.w0, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(T.on_floor, [True, False, False])
    np.testing.assert_array_equal(T.fractions, [0.9, 0.1])
    assert T.packing is not None
    E = gn.Transmission.from_igraph(ig.Graph(n=2, directed=True))
    assert E.n_grains == 2 and E.n_edges == 0 and E.fractions.dtype == np.float64
    with pytest.raises(gn.InputError, match="must be directed"):
        gn.Transmission.from_igraph(ig.Graph(n=2, edges=[(0, 1)]))


def test_imported_flags_and_weights_are_parsed_and_checked_by_grain():
    # (flags read as text were all True: numpy's bool conversion of any non-empty string)
    import igraph as ig
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(3))
    g.add_edge(2, 1, q=1.0)
    for k, f in enumerate(["true", "false", "false"]):
        g.nodes[k]["on_floor"] = f
    np.testing.assert_array_equal(gn.Transmission.from_networkx(g).on_floor, [True, False, False])
    g.nodes[1]["on_floor"] = "maybe"
    with pytest.raises(gn.InputError, match=r"^on_floor of grain 20 must be true/false .*got 'maybe'$"):
        gn.Transmission.from_networkx(g, packing=line())
    g.nodes[1]["on_floor"] = "false"
    g.nodes[2]["w0"] = "heavy"
    with pytest.raises(gn.InputError, match="w0 must be numeric"):
        gn.Transmission.from_networkx(g)
    g.nodes[2]["w0"] = "2.5"  # text that is a number is read as the number
    np.testing.assert_array_equal(gn.Transmission.from_networkx(g).w0, [1.0, 1.0, 2.5])
    h = ig.Graph(n=3, edges=[(2, 1)], directed=True)
    h.vs["on_floor"] = ["yes", "no", "no"]
    h.es["q"] = [1.0]
    np.testing.assert_array_equal(gn.Transmission.from_igraph(h).on_floor, [True, False, False])
    with pytest.raises(gn.InputError, match="every edge needs the attribute 'f'"):
        gn.Transmission.from_igraph(h, fraction="f")
    h.vs["w0"] = [1.0, None, 2.0]
    with pytest.raises(gn.InputError, match="w0 has a non-finite value"):
        gn.Transmission.from_igraph(h)


def test_non_numeric_fractions_are_named():
    with pytest.raises(gn.InputError, match="^fractions must be numeric"):
        gn.Transmission(3, [2], [1], ["half"])
    T = chain()
    with pytest.raises(gn.InputError, match="^fractions must be numeric"):
        T.with_fractions(["half", "all"])


def test_a_repeated_edge_among_scattered_ids_names_the_packing_ids():
    n = 400
    perm = np.random.default_rng(5).permutation(n)
    src, dst = np.r_[perm[1:], perm[7]], np.r_[perm[:-1], perm[6]]  # the edge perm[7] -> perm[6] twice
    x = np.column_stack([np.arange(n) * 3.0, np.zeros(n)])
    pk = gn.Packing(x, 1.0, ids=np.arange(n) + 1000, on_floor=np.zeros(n, bool))
    T = gn.Transmission(n, perm[1:], perm[:-1], np.ones(n - 1), packing=pk, check=False)
    assert not T._local
    with pytest.raises(gn.InputError, match=rf"^edge grain {perm[7] + 1000} -> grain {perm[6] + 1000} "
                                            "is given more than once$"):
        gn.Transmission(n, src, dst, np.ones(n), packing=pk)
