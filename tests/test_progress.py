"""Progress bars: on a terminal only, in the Python API and the CLI, with one switch
(``progress=``, else ``GRANET_PROGRESS``, else whether stderr is a terminal)."""

import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest

import granet as gn
from granet import _progress

REPO = Path(__file__).resolve().parents[1]

# the pipeline's bars with their default progress=None; the size rule (bars from 100000
# grains on) is lowered to 0 so that only the terminal rule can keep them off
PIPELINE = """
import granet as gn, granet._progress as P
P.AUTO_MIN_GRAINS = 0
pk, K = gn.generate.deposition(300, seed=1)
C = gn.navigation_map(pk, contacts=K)
print(C.n_pairs > K.n_pairs)
"""


def run(code, switch=None):
    """Run ``code`` in a new interpreter with stderr a pipe; its stderr as written (no newline
    translation, so that tqdm's ``\\r`` stays visible)."""
    env = {k: v for k, v in os.environ.items() if k != _progress.ENV}
    if switch is not None:
        env[_progress.ENV] = switch
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, env=env, cwd=REPO)
    assert out.returncode == 0, out.stderr.decode()
    return out.stdout.decode(), out.stderr.decode()


def test_no_progress_output_reaches_a_pipe_by_default():
    out, err = run(PIPELINE)
    assert out.strip() == "True"
    assert err == ""


def test_the_switch_forces_bars_on():
    """The control of the test above: the same pipe does receive both bars when forced."""
    err = run(PIPELINE, "1")[1]
    assert "\r" in err and "deposition" in err and "navigation map" in err


def test_the_cli_draws_no_bar_into_a_pipe(tmp_path, capsys, monkeypatch):
    """``granet generate`` (a bar from 5000 grains on) under pytest's capture: not a terminal."""
    from granet.cli import main

    monkeypatch.delenv(_progress.ENV, raising=False)
    args = ["generate", "deposition", "5000", "--seed", "1", "-o"]
    assert main(args + [str(tmp_path / "a.csv")]) == 0
    assert "grain/s" not in capsys.readouterr().err
    monkeypatch.setenv(_progress.ENV, "1")
    assert main(args + [str(tmp_path / "b.csv")]) == 0
    assert "grain/s" in capsys.readouterr().err
    assert main(args + [str(tmp_path / "c.csv"), "--progress", "off"]) == 0  # the option wins
    assert "grain/s" not in capsys.readouterr().err


class Tty:
    def __init__(self, tty=True):
        self.tty = tty

    def isatty(self):
        return self.tty

    def write(self, text):
        pass

    def flush(self):
        pass


@pytest.fixture
def terminal(monkeypatch):
    """``terminal(tty)`` makes stderr a terminal or not (called in the test: pytest's capture
    sets sys.stderr again between a fixture and the test), with GRANET_PROGRESS unset."""
    monkeypatch.delenv(_progress.ENV, raising=False)
    return lambda tty=True: monkeypatch.setattr(sys, "stderr", Tty(tty))


def test_auto_draws_on_a_terminal_only(terminal, monkeypatch):
    terminal()
    assert _progress.wanted() is True
    assert _progress.wanted(grains=_progress.AUTO_MIN_GRAINS) is True
    assert _progress.wanted(grains=_progress.AUTO_MIN_GRAINS - 1) is False  # done before it says anything
    terminal(False)
    assert _progress.wanted() is False
    monkeypatch.setattr(sys, "stderr", object())  # no isatty at all
    assert _progress.wanted() is False


@pytest.mark.parametrize("value, expected", [("1", True), ("on", True), (" Yes ", True),
                                             ("0", False), ("off", False), ("FALSE", False),
                                             ("", None)])
def test_the_environment_switch(terminal, monkeypatch, value, expected):
    terminal(False)
    monkeypatch.setenv(_progress.ENV, value)
    assert _progress.wanted() is (False if expected is None else expected)
    # forced on, also below the size of automatic bars
    assert _progress.wanted(grains=1) is (expected is True)


def test_an_explicit_progress_argument_wins(terminal, monkeypatch):
    terminal()
    monkeypatch.setenv(_progress.ENV, "1")
    assert _progress.wanted(False) is False
    monkeypatch.setenv(_progress.ENV, "0")
    assert _progress.wanted(True, grains=1) is True


def test_a_bad_switch_is_an_input_error_naming_it(monkeypatch):
    monkeypatch.setenv(_progress.ENV, "sometimes")
    with pytest.raises(gn.InputError, match=r"GRANET_PROGRESS must be 1 .* or 0 .*'sometimes'"):
        _progress.wanted()
    assert _progress.wanted(False) is False  # not read when the argument decides


def test_bars_count_what_they_are_told(terminal):
    terminal()
    with _progress.bar(None, total=3, desc="x") as b:
        b.update(3)
        assert (b.n, b.total, b.disable) == (3, 3, False)
    with _progress.bar(False, total=3) as b:
        assert b.disable


@pytest.mark.parametrize("quiet, choice, expected", [(False, "auto", None), (False, "on", True),
                                                     (False, "off", False), (True, "on", False),
                                                     (True, "auto", False)])
def test_the_command_line_options(quiet, choice, expected):
    assert _progress.from_cli(quiet, choice) is expected


def test_both_command_lines_take_the_same_options(monkeypatch):
    from granet.cli import _commands
    from granet.ensembles._cli import add_arguments

    ens = add_arguments(argparse.ArgumentParser())
    assert ens.parse_args(["s.toml", "--progress", "off"]).progress == "off"
    assert ens.parse_args(["s.toml"]).progress == "auto"
    monkeypatch.setenv(_progress.ENV, "1")
    assert _commands.progress(argparse.Namespace(quiet=False, progress="auto")) is True
    monkeypatch.setenv(_progress.ENV, "0")
    assert _commands.progress(argparse.Namespace(quiet=False, progress="on")) is True
