"""The realdata fixture lives in tests/conftest.py (shared with the other stages)."""
