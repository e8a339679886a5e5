import pytest

import granet as gn
from granet.ensembles import load_spec, plan, realisation_key
from granet.ensembles._spec import expand_params, seed_list
from granet.ensembles._cli import parse_seeds


def test_seed_forms():
    assert seed_list(3) == [0, 1, 2]
    assert seed_list({"start": 5, "count": 2}) == [5, 6]
    assert seed_list([9, 2]) == [9, 2]
    for bad in ([1, 1], [], -1, [-2], "3", True, [1.5]):
        with pytest.raises(gn.InputError):
            seed_list(bad)


def test_params_grid_and_points():
    pts = expand_params({"transmission.rule": ["uniform", "random"], "packing.n": [10, 20]})
    assert pts == [{"transmission.rule": "uniform", "packing.n": 10},
                   {"transmission.rule": "uniform", "packing.n": 20},
                   {"transmission.rule": "random", "packing.n": 10},
                   {"transmission.rule": "random", "packing.n": 20}]
    assert expand_params([{"packing.n": 5}]) == [{"packing.n": 5}]
    assert expand_params(None) == [{}]
    for bad in ({"rule": [1]}, {"statistics.bins": [3]}, {"packing.n": []}, {"nosuch.x": [1]}):
        with pytest.raises(gn.InputError):
            expand_params(bad)


def test_key_depends_on_realisation_not_on_aggregation():
    a = load_spec({"packing": {"n": 100}})
    b = load_spec({"packing": {"n": 100}, "statistics": {"bins": 7}, "ensemble": {"seeds": 4}})
    c = load_spec({"packing": {"n": 101}})
    d = load_spec({"packing": {"n": 100}, "transmission": {"rule": "random"}})
    assert realisation_key(a, 0) == realisation_key(b, 0)
    assert len({realisation_key(a, 0), realisation_key(a, 1), realisation_key(c, 0),
                realisation_key(d, 0)}) == 4


def test_plan_dedupes_equal_points():
    spec, tasks = plan({"packing": {"n": 50}}, seeds=2, params={"packing.n": [50, 50, 60]})
    assert [(t["point"], t["seed"]) for t in tasks] == [(0, 0), (0, 1), (2, 0), (2, 1)]


def test_toml_file_and_relative_paths(tmp_path):
    (tmp_path / "s.toml").write_text(
        '[packing]\nn = 50\nradii = [0.8, 1.2]\n'
        '[analysis]\nextra = ["mine.py:f"]\n'
        '[ensemble]\nseeds = 3\nout = "res"\n'
        '[params]\n"transmission.rule" = ["uniform", "random"]\n')
    spec = load_spec(tmp_path / "s.toml")
    assert spec["packing"]["radii"] == [0.8, 1.2]
    assert spec["analysis"]["extra"] == [f"{tmp_path / 'mine.py'}:f"]
    assert spec["ensemble"]["out"] == str(tmp_path / "res")
    assert spec["network"]["navigation"] == "set"  # default filled in
    _, tasks = plan(tmp_path / "s.toml")
    assert len(tasks) == 6


@pytest.mark.parametrize("text, err, words", [
    ("[packing\nn = 3\n", gn.FormatError, ["s.toml", "line 1"]),
    ("[pakcing]\nn = 3\n", gn.InputError, ["pakcing"]),
    ("[network]\nnavigation = 'voronoi'\n", gn.InputError, ["navigation", "voronoi"]),
    ("[packing]\ngenerator = 'nosuch'\n", gn.InputError, ["nosuch"]),
    ("[packing]\ngrains = 'g.csv'\n", gn.InputError, ["contacts"]),
    ("[analysis]\ntables = ['grain']\n", gn.InputError, ["tables"]),
    ("[statistics]\nrange = [3.0, 1.0]\n", gn.InputError, ["range"]),
    ("[transmission]\norientation = 'supports'\nrule = 'balance'\n", gn.InputError, ["supports"]),
])
def test_bad_specs_are_named(tmp_path, text, err, words):
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(err) as info:
        load_spec(p)
    for w in words:
        assert w in str(info.value)


def test_missing_spec_file(tmp_path):
    with pytest.raises(gn.InputError, match="no such file"):
        load_spec(tmp_path / "nope.toml")


def test_cli_seeds():
    assert parse_seeds("4") == 4 and parse_seeds("2:5") == [2, 3, 4] and parse_seeds("7,3") == [7, 3]
    with pytest.raises(gn.InputError):
        parse_seeds("a:b")
