"""Fixtures of the contract suite (helpers: _contract.py)."""

import pytest


@pytest.fixture
def tmp_file(tmp_path):
    f = tmp_path / "a_file"
    f.write_text("not a folder\n")
    return f
