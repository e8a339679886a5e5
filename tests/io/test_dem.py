"""The RigidLibrary DEM contact list (Henkes' 2D frictional shear simulation)."""

import numpy as np
import pytest

import granet as gn
from granet.io import from_tables, read_contacts, read_grains


def write(path, text):
    path.write_text(text)
    return path


def test_small_rigidlibrary_snapshot(tmp_path):
    write(tmp_path / "PosVel1.dat", "0 1 0 0 0 0 1\n2 1 0 0 0 0 2\n1 2.7320508 0 0 0 0 1\n")
    write(tmp_path / "posinit.dat", "0 0 0 1\n0 0 0 1\n0 0 0 1\n")
    write(tmp_path / "Contact1.dat", "2 0 -0.5 -0.8660254 0 1.0 0.1 0.05\n2 1 0.5 -0.8660254 1 1.0 0 0\n")
    g = read_grains(tmp_path / "PosVel1.dat")
    c = read_contacts(tmp_path / "Contact1.dat")
    assert g.columns.tolist() == ["id", "x", "y", "r", "z_dem"]
    np.testing.assert_allclose(c["ft"], [0.15, 0.0])
    assert c["fullmobi"].tolist() == [0, 1]
    pk, K, f = from_tables(g, c)
    T = gn.transmission(pk, K, rule="measured", forces=f)
    assert T.n_edges == 2
    write(tmp_path / "posinit.dat", "0 0 0 1\n")
    with pytest.raises(gn.FormatError, match="has 1 rows but"):
        read_grains(tmp_path / "PosVel1.dat")
    write(tmp_path / "Contact2.dat", "2 0 -0.5 -0.8660254 0 1.0 0.1\n")
    with pytest.raises(gn.FormatError, match="expected at least 8 columns"):
        read_contacts(tmp_path / "Contact2.dat")


@pytest.mark.realdata
def test_henkes_shear_simulation(realdata):
    d = realdata / "henkes-2d-frictional-shear-sim"
    g = read_grains(d / "PosVel5000.dat")
    c = read_contacts(d / "Contact5000.dat")
    # SOURCE.txt: 1024 grains (r 0.80..1.20), 1928 contacts, box L = 62.7755 (Lees-Edwards)
    assert len(g) == 1024 and len(c) == 1928
    assert g["r"].between(0.8, 1.2).all() and g.attrs["periods"] == [62.7755]
    assert g.attrs["bc"] == "Periodic_Edwards"
    # the per-particle contact numbers of PosVel match the contact list exactly
    z = np.bincount(np.r_[c["i"], c["j"]], minlength=1024)
    np.testing.assert_array_equal(z, g["z_dem"])
    assert np.isclose(z.mean(), 3.77, atol=0.005)
    # stored normals are unit vectors from i to j; away from the sheared boundary they agree
    # with the minimum-image branch vectors; 40 contacts cross it (x shift ~ L/2) and are images
    with pytest.warns(gn.GranetWarning, match="dropped 40 contacts"):
        pk, K, forces = from_tables(g, c)
    assert K.n_pairs == 1888
    n = K.attrs["normal"]
    u = pk.displacement(K.pairs[:, 0], K.pairs[:, 1])
    u /= np.linalg.norm(u, axis=1)[:, None]
    assert np.einsum("ij,ij->i", n, u).min() > 0.999
    # overlapping (or touching) disks: |d| <= r_i + r_j
    dist = np.linalg.norm(pk.displacement(K.pairs[:, 0], K.pairs[:, 1]), axis=1)
    assert np.all(dist <= (pk.radii[K.pairs[:, 0]] + pk.radii[K.pairs[:, 1]]) * (1 + 1e-6))
    # kept as images, their forces follow the stored normals
    pk2, K2, f2 = from_tables(g, c, images="keep")
    assert K2.n_pairs == 1928
    # force magnitudes: |f|^2 = fn^2 + ft^2 (ft = ft1 + ft2, RigidLibrary's reading)
    fn, ft = K2.attrs["fn"], K2.attrs["ft"]
    np.testing.assert_allclose(np.linalg.norm(f2, axis=1) ** 2, fn ** 2 + ft ** 2, rtol=1e-12)
    np.testing.assert_allclose(c["ft"], c["ft1"] + c["ft2"], rtol=0, atol=0)
    # Coulomb on the first part (mu = 0.1): |ft1| <= mu fn, with equality exactly where fullmobi = 1
    assert np.all(np.abs(c["ft1"]) <= 0.1 * c["fn"] * (1 + 1e-12))
    mob = c["fullmobi"] == 1
    assert int(mob.sum()) == 541
    np.testing.assert_allclose(np.abs(c.loc[mob, "ft1"]), 0.1 * c.loc[mob, "fn"], rtol=1e-12)
    # a sheared, gravity-free box still yields a DAG and full conservation (with no floor to speak
    # of, most of the weight ends unsupported, and propagate says so)
    T = gn.transmission(pk, K, rule="measured", forces=forces)
    with pytest.warns(gn.GranetWarning, match=r"[0-9.]+% of the applied weight ends unsupported"):
        res = gn.propagate(T)
    np.testing.assert_allclose(res.floor.sum() + res.unsupported.sum(), pk.weights.sum(), rtol=1e-12)
