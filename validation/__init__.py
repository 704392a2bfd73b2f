"""Validation studies of the theory against the MD engine (issue 5); see docs/validation.md."""
