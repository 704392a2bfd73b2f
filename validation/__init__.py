"""Validation studies of the theory against the MD engine; see docs/validation.md."""
