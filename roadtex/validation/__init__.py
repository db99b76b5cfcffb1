"""Validation against a generated campaign's ground truth (validation rules and tests only)."""
