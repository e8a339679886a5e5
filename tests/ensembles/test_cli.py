import argparse

import pandas as pd
import pytest

from granet.ensembles._cli import add_parser, main

# small depositions with a Delaunay C have a few thin layers, and the layering says so: not what
# these tests check
pytestmark = pytest.mark.filterwarnings("ignore:degenerate layering:granet.GranetWarning")


def test_subcommand_hook_and_outputs(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('[packing]\nn = 200\n[network]\nnavigation = "delaunay"\n'
                                     '[ensemble]\nseeds = 3\n')
    top = argparse.ArgumentParser(prog="granet")
    add_parser(top.add_subparsers(dest="command"))
    args = top.parse_args(["ensemble", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
                           "--scheduler", "serial", "--seeds", "0:2", "-q"])
    assert args.run(args) == 0
    assert "2 realisations" in capsys.readouterr().out
    stats = {p.stem for p in (tmp_path / "o" / "statistics").glob("*.parquet")}
    assert stats == {"layers", "scalars", "pdf", "roughness"}
    sc = pd.read_parquet(tmp_path / "o" / "statistics" / "scalars.parquet")
    assert sc.loc[sc.quantity == "n_grains", "mean"].item() == 200
    # same command with the spec's 3 seeds: resumes, computes 1
    assert main([str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--scheduler", "serial",
                 "-q"]) == 0
    assert "(1 computed now)" in capsys.readouterr().out


def test_errors_are_one_line(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text('[network]\nnavigation = "nope"\n')
    assert main([str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "navigation" in err and "nope" in err
    (tmp_path / "s.toml").write_text('[packing]\nn = 100\n')
    assert main([str(tmp_path / "s.toml"), "--seeds", "3", "--scheduler", "serial", "-q"]) == 1
    assert "--out" in capsys.readouterr().err
