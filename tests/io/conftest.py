from pathlib import Path

import pytest

REALDATA = Path(__file__).parents[2].parent / "shared" / "realdata"


@pytest.fixture
def realdata():
    """The folder of measured data beside the clone (../shared/realdata); skip if absent."""
    if not REALDATA.is_dir():
        pytest.skip(f"real data folder {REALDATA} is absent (CI puts ../shared beside the clone)")
    return REALDATA
