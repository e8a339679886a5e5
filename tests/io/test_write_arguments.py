"""Every public writer and table builder of granet.io checks its arguments: an InputError naming the
function, the argument and what it got (never an AttributeError from inside), and no file written."""

import re

import numpy as np
import pandas as pd
import pytest

import granet as gn


@pytest.fixture(scope="module")
def run():
    pk = gn.Packing([[1.0, 1.0 + 3 ** 0.5], [0.0, 1.0], [2.0, 1.0]], 1.0, ids=[30, 10, 20])
    K = gn.contacts(pk)
    T = gn.transmission(pk, K)
    res = gn.propagate(T)
    grains, contacts = gn.io.to_tables(pk, K)
    return dict(pk=pk, K=K, T=T, res=res, lay=gn.layers(K, T), grains=grains, contacts=contacts,
                frames=[(0, grains, contacts)])


#: writer: (its arguments in order, with the path first; names of the run fixture)
WRITERS = {
    "write_table": ("t.csv", "grains"),
    "write_grains": ("g.csv", "pk"),
    "write_contacts": ("c.csv", "K"),
    "write_graphml": ("g.graphml", "pk", "K"),
    "write_vtp": ("g.vtp", "grains", "contacts"),
    "write_dump": ("g.dump", "pk"),
    "write_pvd": ("g.pvd", "frames"),
}


def test_every_public_writer_is_checked_here():
    writers = {n for n in gn.io.__all__ if n.startswith("write_")}
    assert writers == set(WRITERS)


def _args(run, tmp_path, name):
    path, *rest = WRITERS[name]
    return tmp_path / path, [run[r] for r in rest]


@pytest.mark.parametrize("name", WRITERS)
def test_the_writers_work_with_their_arguments_in_order(run, tmp_path, name):
    if name in ("write_vtp", "write_pvd"):
        pytest.importorskip("vtk")  # the argument checks below run before vtk is imported
    path, rest = _args(run, tmp_path, name)
    getattr(gn.io, name)(path, *rest)
    assert path.is_file()


@pytest.mark.parametrize("as_str", [True, False])
@pytest.mark.parametrize("name", WRITERS)
def test_swapped_path_and_data_name_the_function_the_argument_and_what_it_got(run, tmp_path, name, as_str):
    path, rest = _args(run, tmp_path, name)
    path = str(path) if as_str else path
    with pytest.raises(gn.InputError) as e:
        getattr(gn.io, name)(rest[0], path, *rest[1:])
    msg = str(e.value)
    got = "a DataFrame" if isinstance(rest[0], pd.DataFrame) else f"a {type(rest[0]).__name__}"
    assert msg.startswith(f"{name}: argument path must be a file path") and got in msg, msg
    assert "swapped" in msg
    assert not list(tmp_path.iterdir())  # nothing written, not even a temporary file


@pytest.mark.parametrize("name, argument, value, wanted", [
    ("write_table", "table", [1, 2], "a pandas DataFrame, got a list"),
    ("write_table", "format", 5, "'csv', 'tsv' or 'parquet' or None, got int 5"),
    ("write_grains", "pk", "grains.csv", "a Packing or a DataFrame, got str 'grains.csv' (a file path"),
    ("write_grains", "propagation", np.ones(3), "a Propagation or None, got a ndarray"),
    ("write_grains", "layering", "layers", "a Layering or None, got str 'layers'"),
    ("write_contacts", "K", np.zeros((2, 2)), "a Contacts graph or a DataFrame, got a ndarray"),
    ("write_contacts", "transmission", "T", "a Transmission or None, got str 'T'"),
    ("write_contacts", "propagation", 1.0, "a Propagation or None, got float 1.0"),
    ("write_graphml", "grains", "g.csv", "a grains DataFrame or a Packing, got str 'g.csv'"),
    ("write_graphml", "contacts", [(30, 10)], "a contacts DataFrame or a Contacts graph or None, got a list"),
    ("write_graphml", "directed", "yes", "True or False, got str 'yes'"),
    ("write_vtp", "grains", "pk", "a grains DataFrame (granet.io.to_tables), got a Packing"),
    ("write_vtp", "contacts", "K", "a contacts DataFrame or None, got a Contacts"),
])
def test_a_wrong_argument_is_named_with_what_it_got(run, tmp_path, name, argument, value, wanted):
    path, rest = _args(run, tmp_path, name)
    value = run.get(value, value) if isinstance(value, str) and name == "write_vtp" else value
    if argument in ("table", "pk", "K", "grains"):
        args, kw = [value], {}
    else:
        args, kw = rest[:1], {argument: value}
    with pytest.raises(gn.InputError, match=re.escape(f"{name}: argument {argument} must be {wanted}")):
        getattr(gn.io, name)(path, *args, **kw)
    assert not path.exists()


@pytest.mark.parametrize("call, message", [
    (lambda r: gn.io.grain_results("grains.csv"), "grain_results: argument pk must be a Packing, got str"),
    (lambda r: gn.io.grain_results(r["pk"], r["lay"]), "argument propagation must be a Propagation or None, "
                                                      "got a Layering"),
    (lambda r: gn.io.contact_results(r["pk"]), "contact_results: argument K must be a Contacts graph, got a "
                                               "Packing"),
    (lambda r: gn.io.contact_results(r["K"], r["res"]), "argument transmission must be a Transmission or None, "
                                                        "got a Propagation"),
    (lambda r: gn.io.transmission_table(r["K"]), "transmission_table: argument T must be a Transmission, got "
                                                 "a Contacts"),
    (lambda r: gn.io.transmission_table(r["T"], r["T"]), "argument propagation must be a Propagation or None"),
])
def test_the_table_builders_check_their_arguments(run, call, message):
    with pytest.raises(gn.InputError, match=re.escape(message)):
        call(run)


def test_results_of_another_packing_are_refused(run, tmp_path):
    other = gn.Packing([[0.0, 1.0], [2.0, 1.0]], 1.0)
    res2 = gn.propagate(gn.transmission(other, gn.contacts(other)))
    with pytest.raises(gn.InputError, match="write_grains: argument propagation has 2 grains, the packing 3"):
        gn.io.write_grains(tmp_path / "g.csv", run["pk"], res2)
    with pytest.raises(gn.InputError, match="transmission_table: argument propagation has"):
        gn.io.transmission_table(run["T"], res2)
    assert not (tmp_path / "g.csv").exists()


def test_a_table_with_results_to_add_is_refused_not_ignored(run, tmp_path):
    with pytest.raises(gn.InputError, match="write_grains: propagation, layering and extra columns need a Packing"):
        gn.io.write_grains(tmp_path / "g.csv", run["grains"], run["res"])
    with pytest.raises(gn.InputError, match="write_contacts: transmission, propagation and extra columns"):
        gn.io.write_contacts(tmp_path / "c.csv", run["contacts"], chain=[1, 0])


def test_graphml_of_a_grains_table_with_a_contacts_graph(run, tmp_path):
    """A grains table with the Contacts graph (not its table) used to end in an AttributeError."""
    p = tmp_path / "k.graphml"
    gn.io.write_graphml(p, run["grains"], run["K"])
    c = gn.io.read_contacts(p)
    ids = np.asarray(run["pk"].ids)
    want = sorted(map(sorted, ids[run["K"].pairs].tolist()))
    assert sorted(map(sorted, c[["i", "j"]].values.tolist())) == want
    loose = gn.Contacts(3, run["K"].pairs)  # no packing: no ids for its ends
    with pytest.raises(gn.InputError, match="without a packing has no grain ids"):
        gn.io.write_graphml(tmp_path / "l.graphml", run["grains"], loose)
