"""granet.io shows only its public names: dir() and ``import *`` give ``__all__``, each documented."""

import granet as gn
import granet.io as gio


def test_dir_lists_exactly_the_public_names():
    assert dir(gio) == sorted(gio.__all__)
    assert not [n for n in dir(gio) if n.startswith("_")]
    for private in ("Path", "re", "warnings", "read_grains_csv", "snapshots", "_lammps"):
        assert private not in dir(gio)
    assert "io" in dir(gn) and gn.io is gio


def test_star_import_gives_the_public_names_and_each_is_documented():
    ns = {}
    exec("from granet.io import *", ns)
    assert sorted(k for k in ns if k != "__builtins__") == sorted(gio.__all__)
    undocumented = [n for n in gio.__all__ if callable(getattr(gio, n)) and not (getattr(gio, n).__doc__ or "").strip()]
    assert not undocumented, undocumented


def test_the_names_left_out_of_dir_stay_reachable():
    # the per-format readers are used by the command line and by users of earlier versions
    assert callable(gio.snapshots) and callable(gio.read_dump_grains)
