"""Normative tables and formulas, one module per standard."""
