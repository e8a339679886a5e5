"""The documentation site builds with warnings as errors and has its front page, the model
page, the errors and performance pages, the API reference (one page per subpackage) and the
notebooks."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_sphinx_site_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx", reason='the docs extra is not installed: pip install -e ".[docs]"')
    pytest.importorskip("numpydoc")
    pytest.importorskip("myst_nb")
    out = tmp_path / "html"
    r = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                        "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)],
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr[-4000:]
    for page in ["index.html", "model.html", "cli.html", "errors.html", "performance.html",
                 "api/index.html", "api/granet.html",
                 "api/weights.html", "api/layering.html", "notebooks/01_quickstart.html"]:
        assert (out / page).is_file(), f"{page} is missing from the built site"
    model = (out / "model.html").read_text(encoding="utf-8")
    assert "Errata in the paper" in model and 'href="api/granet.html#granet.Packing"' in model
    api = (out / "api" / "weights.html").read_text(encoding="utf-8")
    assert 'id="granet.weights.pressure"' in api          # generated from the docstring
    assert 'id="granet.propagate"' in (out / "api" / "granet.html").read_text(encoding="utf-8")
    assert "--rule" in (out / "cli.html").read_text(encoding="utf-8")
    errors = (out / "errors.html").read_text(encoding="utf-8")      # the README links these two
    assert 'href="api/granet.html#granet.FormatError"' in errors and "Atomic writes" in errors
    assert "NUMBA_CACHE_DIR" in (out / "performance.html").read_text(encoding="utf-8")
