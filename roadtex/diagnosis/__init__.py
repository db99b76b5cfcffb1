"""Diagnosis: what the simulation gets wrong, which physical cause, and how much a named model
extension gains on held-out data."""
