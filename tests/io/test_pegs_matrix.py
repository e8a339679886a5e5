"""PeGS dense adjacency matrices: committed fixtures (asymmetric, one-sided), detection, merging, errors."""

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import granet as gn
from granet.io import detect_format, read_contacts, read_grains

DATA = Path(__file__).resolve().parents[1] / "data" / "pegs"
PRE = "Step09_0001_solved_"
NORM = DATA / (PRE + "NormWeightedAdjacencyMatrix.dlm")
TAN = DATA / (PRE + "TanWeightedAdjacencyMatrix.dlm")
BIN = DATA / (PRE + "BinaryAdjacencyMatrix.dlm")
PART = DATA / (PRE + "ParticleData.dlm")

# the fixture's entries, as written (row = disk fitted, column = neighbour); merged by hand
EXPECTED = {  # (i, j): (fn, fn_ij, fn_ji, ft)
    (1, 2): (0.6, 0.5, 0.7, 0.02), (1, 4): (1.1, 1.2, 1.0, -0.15), (2, 3): (0.4, 0.4, 0.4, 0.0),
    (2, 4): (1.0, 0.9, 1.1, 0.1), (2, 5): (0.7, 0.8, 0.6, -0.05), (3, 5): (1.4, 1.3, 1.5, 0.15),
    (3, 8): (0.02, np.nan, 0.02, 0.0), (4, 5): (0.05, 0.05, np.nan, 0.01),
    (4, 6): (1.8, 2.0, 1.6, -0.2), (5, 6): (2.1, 1.9, 2.3, 0.3),
}


def read_all(path=NORM, **kw):
    with pytest.warns(gn.GranetWarning, match="2 contacts are fitted on one disk only"):
        return read_contacts(path, **kw)


def test_detected_by_content_whatever_the_file_is_called(tmp_path):
    for p in (NORM, TAN, BIN, PART):
        assert detect_format(p) == "pegs-matrix"
    odd = tmp_path / "forces_Adjacency.txt"      # "adjacency" in the name no longer decides
    shutil.copy(NORM, odd)
    assert detect_format(odd) == "pegs-matrix"
    with pytest.raises(gn.InputError, match="not named like a PeGS matrix.*files="):
        read_contacts(odd)
    c = read_all(odd, files={"norm": odd})
    assert len(c) == 10 and "ft" not in c.columns


def test_merge_policy_one_sided_and_values():
    c = read_all()
    assert [tuple(p) for p in c[["i", "j"]].to_numpy()] == sorted(EXPECTED)
    exp = np.array([EXPECTED[k] for k in sorted(EXPECTED)])
    np.testing.assert_allclose(c["fn"], exp[:, 0], rtol=1e-12)
    np.testing.assert_allclose(c["fn_ij"], exp[:, 1], rtol=1e-12)
    np.testing.assert_allclose(c["fn_ji"], exp[:, 2], rtol=1e-12)
    np.testing.assert_allclose(c["ft"], exp[:, 3], rtol=1e-12, atol=1e-15)
    assert c["sides"].tolist() == [2, 2, 2, 2, 2, 2, 1, 1, 2, 2]
    rep = c.attrs["report"]
    assert (rep["disks"], rep["entries"], rep["contacts"]) == (8, 18, 10)
    assert rep["one_sided"].values.tolist() == [[3, 8, 8], [4, 5, 4]]
    assert set(rep["files"]) == {"fn", "ft", "binary", "particles"}
    with pytest.warns(gn.GranetWarning):
        drop = read_contacts(NORM, one_sided="drop")
    assert len(drop) == 8 and (drop["sides"] == 2).all()
    with pytest.raises(gn.FormatError, match=r"line 8 column 3: 2 contacts are fitted on one disk only, e.g. disks 8 and 3"):
        read_contacts(NORM, one_sided="error")


def test_any_subset_and_any_member_gives_the_same_contacts(tmp_path):
    full = read_all()
    for member in (TAN, BIN, PART):
        pd.testing.assert_frame_equal(read_all(member), full)
    only = tmp_path / "only"
    only.mkdir()
    shutil.copy(NORM, only / NORM.name)
    c = read_all(only / NORM.name)
    np.testing.assert_allclose(c["fn"], full["fn"])
    assert "ft" not in c.columns and set(c.attrs["report"]["files"]) == {"fn"}
    shutil.copy(BIN, only / BIN.name)                   # binary alone: the contact network
    shutil.copy(TAN, only / TAN.name)
    (only / NORM.name).unlink()
    c = read_all(only / BIN.name)
    assert c[["i", "j"]].values.tolist() == full[["i", "j"]].values.tolist()
    assert "fn" not in c.columns and "ft" in c.columns


def test_particle_data_columns_are_documented_not_guessed():
    g = read_grains(PART)
    assert g.columns.tolist() == ["id", "x", "y", "r", "pegs_col5"]
    assert g["id"].tolist() == list(range(1, 9)) and (g["r"] == 10).all()
    assert "z" not in g.columns                     # never read as 3D id, x, y, z, r
    pd.testing.assert_frame_equal(read_grains(NORM), g)   # the positions beside a matrix
    pk, K, forces = gn.io.from_tables(g, read_all(), down=[0, 1])   # image coordinates: y down
    assert K.n_pairs == 10 and forces.shape == (10, 2)
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    res = gn.propagate(T)
    np.testing.assert_allclose(res.floor.sum() + res.unsupported.sum(), pk.weights.sum(), rtol=1e-12)


@pytest.mark.parametrize("edit, message", [
    (lambda rows: rows[:-1], r"matrix is N x N, this one is 7 x 8"),
    (lambda rows: rows[:2] + [rows[2].replace("0.4", "x", 1)] + rows[3:], r"line 3 column 2: .*'x'"),
    (lambda rows: rows[:2] + [rows[2] + ",0"] + rows[3:], r"line 3: a PeGS matrix row has 8 entries"),
    (lambda rows: ["0.3" + rows[0][1:]] + rows[1:], r"line 1 column 1: disk 1 is in contact with itself"),
])
def test_malformed_matrices_name_line_and_column(tmp_path, edit, message):
    rows = NORM.read_text().splitlines()
    bad = tmp_path / NORM.name
    bad.write_text("\n".join(edit(rows)) + "\n")
    with pytest.raises(gn.FormatError, match=message):
        read_contacts(bad, format="pegs-matrix")


def test_matrices_of_different_sizes_and_a_bad_binary(tmp_path):
    shutil.copy(NORM, tmp_path / NORM.name)
    rows = BIN.read_text().splitlines()
    (tmp_path / BIN.name).write_text("\n".join(r.rsplit(",", 1)[0] for r in rows[:-1]) + "\n")
    with pytest.raises(gn.FormatError, match="NormWeighted.*8 x 8 matrix, but the other files describe 7 disks"):
        read_contacts(tmp_path / NORM.name)
    (tmp_path / BIN.name).write_text(BIN.read_text().replace("1", "2", 1))
    with pytest.raises(gn.FormatError, match=r"line 1 column 2: a binary adjacency matrix holds 0 or 1"):
        read_contacts(tmp_path / NORM.name)


def test_large_matrix_is_read_without_a_loop_per_entry(tmp_path):
    rng = np.random.default_rng(1)
    n = 400
    a = np.triu(rng.random((n, n)) < 0.01, 1)
    a = a | a.T
    f = np.where(a, rng.uniform(0.1, 1.0, (n, n)), 0.0)
    p = tmp_path / "big_NormWeightedAdjacencyMatrix.dlm"
    np.savetxt(p, f, delimiter=",", fmt="%.6g")
    c = read_contacts(p)
    iu, ju = np.nonzero(np.triu(a, 1))
    assert c[["i", "j"]].values.tolist() == np.column_stack([iu + 1, ju + 1]).tolist()
    fr = np.round(f, 6)
    np.testing.assert_allclose(c["fn"], 0.5 * (f[iu, ju] + f[ju, iu]), rtol=1e-5)


from hypothesis import given, settings, strategies as st  # noqa: E402


def reference_merge(fn, ft):
    """Independent reading of the matrices: a dict walk over the entries (tiny N only)."""
    seen = {}
    n = len(fn)
    for k in range(n):
        for m in range(n):
            if fn[k][m] != 0 or ft[k][m] != 0:
                seen.setdefault((min(k, m), max(k, m)), {})[k] = (fn[k][m], ft[k][m])
    out = {}
    for (a, b), fits in seen.items():
        vals = list(fits.values())
        out[(a + 1, b + 1)] = (sum(v[0] for v in vals) / len(vals), sum(v[1] for v in vals) / len(vals),
                               len(vals), fits.get(a, (np.nan,))[0], fits.get(b, (np.nan,))[0])
    return out


@settings(max_examples=25, deadline=None)
@given(st.integers(7, 12).flatmap(lambda n: st.tuples(
    st.just(n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1), st.floats(0.01, 5), st.floats(-1, 1),
                       st.booleans()), max_size=25))))
def test_merge_equals_an_independent_walk(tmp_path_factory, case):
    n, entries = case
    fn = np.zeros((n, n))
    ft = np.zeros((n, n))
    for k, m, f, t, both in entries:
        if k == m:
            continue
        fn[k, m], ft[k, m] = f, t
        if both:
            fn[m, k], ft[m, k] = 1.5 * f, -t
    folder = tmp_path_factory.mktemp("m")
    for name, a in (("NormWeightedAdjacencyMatrix", fn), ("TanWeightedAdjacencyMatrix", ft)):
        np.savetxt(folder / f"x_{name}.dlm", a, delimiter=",", fmt="%.17g")
    ref = reference_merge(fn, ft)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gn.GranetWarning)
        c = read_contacts(folder / "x_NormWeightedAdjacencyMatrix.dlm")
    got = {(int(r.i), int(r.j)): (r.fn, r.ft, r.sides, r.fn_ij, r.fn_ji) for r in c.itertuples()}
    assert got.keys() == ref.keys()
    for key, want in ref.items():
        np.testing.assert_allclose(got[key], want, rtol=1e-12, atol=1e-15)
    assert len(c.attrs["report"]["one_sided"]) == sum(v[2] == 1 for v in ref.values())


def test_negative_fits_are_reported_and_kept(tmp_path):
    rows = NORM.read_text().splitlines()
    rows[1] = rows[1].replace("0.7", "-0.7", 1)       # disk 2's fit of its contact with disk 1
    (tmp_path / NORM.name).write_text("\n".join(rows) + "\n")
    with pytest.warns(gn.GranetWarning, match="2 contacts are fitted on one disk only"), \
            pytest.warns(gn.GranetWarning, match="1 fitted normal forces are negative"):
        c = read_contacts(tmp_path / NORM.name)
    assert c.attrs["report"]["negative"].values.tolist() == [[1, 2, 2, -0.7]]
    assert c.loc[0, "fn"] == pytest.approx(-0.1)        # mean of 0.5 and -0.7: kept, not hidden
