"""Atomic writers give files the usual (umask) permissions, not mkstemp's private 0600."""

import os
import stat

import pandas as pd

import granet as gn


def test_written_tables_have_umask_permissions(tmp_path):
    mask = os.umask(0o022)
    try:
        path = tmp_path / "t.csv"
        gn.io.write_table(path, pd.DataFrame({"a": [1, 2]}))
        assert stat.S_IMODE(path.stat().st_mode) == 0o644
    finally:
        os.umask(mask)
