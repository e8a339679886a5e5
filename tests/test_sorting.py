"""Sort-based set operations agree with numpy's (slow at scale) reference."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from granet._sorting import group_by_key, groups, present, unique, unique_first

ints = arrays(np.int64, st.integers(0, 60), elements=st.integers(-5, 20))


@given(ints)
def test_unique_and_first(a):
    assert unique(a).tolist() == np.unique(a).tolist()
    vals, first = unique_first(a)
    ref_vals, ref_first = np.unique(a, return_index=True)
    assert vals.tolist() == ref_vals.tolist() and first.tolist() == ref_first.tolist()


@given(ints, st.integers(0, 3))
def test_groups_match_a_pass_per_value(a, mod):
    where = (np.arange(a.size) % 4) >= mod
    got = groups(a, where)
    ref = [(v, np.flatnonzero((a == v) & where)) for v in np.unique(a[where])]
    assert [v for v, _ in got] == [int(v) for v, _ in ref]
    assert all(g.tolist() == r.tolist() for (_, g), (_, r) in zip(got, ref))
    assert sum(g.size for _, g in groups(a)) == a.size


@settings(deadline=None)  # the first call compiles the numba kernel
@given(arrays(np.int64, st.integers(0, 60), elements=st.integers(0, 9)))
def test_present_and_group_by_key(a):
    assert present(10, a).tolist() == np.unique(a).tolist()
    perm, ptr = group_by_key(10, a)
    for k in range(10):
        assert perm[ptr[k]:ptr[k + 1]].tolist() == np.flatnonzero(a == k).tolist()


@settings(deadline=None)
@given(arrays(np.int64, st.integers(0, 80), elements=st.integers(0, 7)),
       arrays(np.int64, st.integers(0, 80), elements=st.integers(0, 7)),
       st.booleans())
def test_pair_first_is_unique_first_of_the_keys(a, b, hub):
    from granet import _sorting

    m = min(a.size, b.size)
    lo, hi = a[:m], b[:m]
    if hub:  # one grain with many partners takes the block-sort branch
        lo = np.r_[lo, np.zeros(40, np.int64)]
        hi = np.r_[hi, np.arange(40)[::-1] % 9]
    n = 10
    ref = unique_first(lo * n + hi)[1].tolist()
    assert _sorting.pair_first(lo, hi, n).tolist() == ref  # small: numpy's sort
    if lo.size:  # the compiled counting sort, used from PAIR_KERNEL_FROM pairs on
        assert _sorting._pair_first(lo, hi, n).tolist() == ref


@given(arrays(np.int64, st.tuples(st.integers(0, 40), st.integers(1, 4)), elements=st.integers(0, 6)),
       st.sampled_from([7, 10**6]))
def test_row_order_is_lexsort(rows, bound):
    from granet.network._nav_tess import row_order

    got = rows[row_order(rows, bound)]
    assert got.tolist() == rows[np.lexsort(rows.T[::-1])].tolist()


def test_writable_views_read_only_arrays_without_copying():
    from granet._sorting import writable
    from granet._validate import readonly

    base = np.arange(6)
    v = writable(readonly(base))
    assert v.flags.writeable and np.shares_memory(v, base) and v.tolist() == base.tolist()
    frozen = np.arange(3)
    frozen.flags.writeable = False  # its own memory is read-only: a copy
    c = writable(frozen)
    assert c.flags.writeable and not np.shares_memory(c, frozen)
    assert writable(base) is base
