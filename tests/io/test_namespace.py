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
    # the per-format readers are used by users of earlier versions (granet itself: granet.io._api)
    assert callable(gio.snapshots) and callable(gio.read_dump_grains)


def test_the_format_families_stay_unlisted_and_list_only_their_readers():
    import granet.io.graphml
    import granet.io.lammps
    import granet.io.pegs
    import granet.io.rigidlibrary
    import granet.io.tables
    import granet.io.vtk  # noqa: F401  (imported: now attributes of granet.io)

    assert dir(gio) == sorted(gio.__all__)
    for family in (gio.lammps, gio.pegs, gio.tables):
        assert dir(family) == sorted(family.__all__)
        assert not [n for n in family.__all__ if n.startswith("_")]
        assert all(hasattr(family, n) for n in family.__all__)
    # granet.io dispatches to the families' very readers
    assert gio.read_dump_grains is gio.lammps.read_dump_grains is gio.lammps._atoms.read_dump_grains
    assert gio.from_tables is gio.tables.from_tables and gio.read_pegs_grains is gio.pegs.read_pegs_grains
    from granet.io import _api

    assert gio.snapshots is _api.snapshots and gio.find_lammps_log is _api.find_lammps_log
