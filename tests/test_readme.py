"""The README as a newcomer reads it: it opens with the two commands, every Python block runs
as written (in order, one namespace, from a clean working directory that sees the committed
``tests/data`` where the repository root has it, so the recipes on "your data" run with the
paths they show and write nothing into the clone), nothing points outside the clone."""

import contextlib
import re
from pathlib import Path

import pytest

from granet import GranetWarning

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```python\n(.*?)^```", README, re.S | re.M)

COMMANDS = [
    'python3 -m pip install -e . && granet analyze --out granet-demo',
    'python3 -m pip install -e ".[test]" && python3 -m pytest -n 2',
]


def test_opens_with_the_two_commands():
    first = re.search(r"```bash\n(.*?)```", README, re.S)
    assert README[:first.start()].strip() == "# granet"       # right under the title
    lines = [ln.split("#")[0].strip() for ln in first.group(1).strip().splitlines()]
    assert lines[:2] == COMMANDS          # the two commands first (optional extras may follow)


def test_ci_runs_the_readme_test_command_verbatim():
    assert COMMANDS[1] in (ROOT / ".ci" / "run").read_text()


def test_nothing_points_outside_the_clone():
    assert "../shared" not in README and "MODEL.md" not in README
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if "://" not in target:
            assert (ROOT / target).exists(), f"the README links to {target}, which is not in the clone"


def test_there_is_a_python_example():
    assert BLOCKS and "gn.datasets.load(" in BLOCKS[0]


@pytest.mark.parametrize("doc", ["README.md", "docs/index.md", "docs/model.md", "docs/cli.md",
                                 "docs/errors.md", "docs/performance.md"])
def test_every_python_block_runs(doc, tmp_path, monkeypatch, capsys):
    blocks = re.findall(r"^```python\n(.*?)^```", (ROOT / doc).read_text(encoding="utf-8"),
                        re.S | re.M)
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "data").symlink_to(ROOT / "tests" / "data", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    ns = {"__name__": "__readme__"}
    for k, code in enumerate(blocks):
        # a block that says it warns ("# warns: ...") must; the others must not (pyproject's filter)
        expect = pytest.warns(GranetWarning) if "# warns" in code else contextlib.nullcontext()
        try:
            with expect:
                exec(compile(code, f"{doc} python block {k + 1}", "exec"), ns)
        except Exception as e:  # noqa: BLE001 - the message names the block
            pytest.fail(f"{doc} python block {k + 1} fails: {type(e).__name__}: {e}")
    if doc in ("README.md", "docs/index.md"):
        assert blocks and "layer" in capsys.readouterr().out


def test_the_orientation_numbers_quoted_are_measured():
    import granet as gn

    pk, K = gn.datasets.load("deposition-2d")
    n = len(gn.transmission(pk, K).report.undersupported)
    assert f"({n} of them in this dataset" in " ".join(README.split())
    assert len(gn.transmission(pk, K, orientation="supports").report.undersupported) == 0


def test_short_and_for_users_with_the_rest_linked():
    assert len(README.splitlines()) <= 130          # timings, kernels, error policy live in docs/
    for page in ["docs/model.md", "docs/errors.md", "docs/performance.md", "docs/cli.md"]:
        assert f"]({page})" in README, f"the README does not link {page}"
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README):
        assert (ROOT / image).stat().st_size < 200_000, f"{image} is too big for the README"


def test_the_tested_lowest_versions_quoted_are_the_declared_ones():
    import importlib.util

    spec = importlib.util.spec_from_file_location("lowest", ROOT / "tools" / "lowest.py")
    lowest = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lowest)
    text = " ".join(README.split())
    for name, version in lowest.lower_bounds(extras=()).items():     # every core dependency
        assert f"{name} {version}" in text, f"the README's tested versions lack {name} {version}"
