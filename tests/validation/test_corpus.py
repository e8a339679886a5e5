"""The malformed-input corpus (tests/validation/corpus.py) through the readers, the API and the CLI.

Each case asserts its own outcome: the expected GranetError subclass whose
message names the file, line, column, id or argument, or a valid (possibly
empty) result. The summary test asserts that over the whole corpus nothing
ends in a raw exception and nothing malformed is accepted silently; the
outcome counts are printed at the end of the pytest run (conftest.py).
"""

import collections

import pytest

from validation import corpus

CASES = corpus.all_cases()
OUTCOMES = collections.Counter()
DETAILS = {}


def _param(case):
    """A case with a known bug elsewhere (``case.known``) is a strict xfail: it must fail until fixed."""
    marks = [pytest.mark.xfail(strict=True, reason=case.known)] if case.known else []
    return pytest.param(case, marks=marks, id=case.name)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_case(case, tmp_path):
    outcome, detail = corpus.judge(case, tmp_path)
    OUTCOMES[outcome] += 1
    DETAILS[case.name] = (outcome, detail)
    assert outcome in corpus.GOOD, f"{case.name}: {outcome}: {detail}"


def test_corpus_summary(tmp_path_factory, record_property):
    """No raw exception, no silent acceptance and no vague message anywhere in the corpus (but the
    known bugs, each a strict xfail in :func:`test_case`)."""
    if len(DETAILS) < len(CASES):  # run alone (-k summary, or xdist on another worker): judge here
        for k, case in enumerate(CASES):
            if case.name not in DETAILS:
                outcome, detail = corpus.judge(case, tmp_path_factory.mktemp(f"c{k}"))
                OUTCOMES[outcome] += 1
                DETAILS[case.name] = (outcome, detail)
    record_property("corpus_size", len(CASES))
    record_property("corpus_outcomes", dict(OUTCOMES))
    known = {c.name for c in CASES if c.known}
    bad = {n: d for n, d in DETAILS.items() if d[0] not in corpus.GOOD and n not in known}
    print(f"malformed-input corpus: {len(CASES)} cases, outcomes {dict(OUTCOMES)}")
    assert not bad, "\n".join(f"{n}: {o}: {d}" for n, (o, d) in sorted(bad.items()))
