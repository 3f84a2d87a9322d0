"""Test and benchmark support: synthetic signals with known truth (numpy only)."""
