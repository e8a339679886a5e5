"""Users only have the clone: no docstring, notebook or document sends them to ../shared or
to a MODEL.md that is not in the repository; the model page it cites instead exists."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_no_reference_outside_the_clone():
    files = [*ROOT.glob("granet/**/*.py"), *ROOT.glob("notebooks/*.ipynb"), *ROOT.glob("docs/*.md"),
             ROOT / "README.md", ROOT / "notebooks" / "README.md"]
    bad = [str(f.relative_to(ROOT)) for f in files
           if "../shared" in (t := f.read_text(encoding="utf-8")) or "MODEL.md" in t]
    assert not bad, f"these cite ../shared or MODEL.md, which a clone does not have: {bad}"
    assert (ROOT / "docs" / "model.md").is_file() and (ROOT / "LICENSE").is_file()
    assert "BSD 3-Clause" in (ROOT / "LICENSE").read_text()
