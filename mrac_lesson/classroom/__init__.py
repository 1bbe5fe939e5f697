"""Serving a class: a student's copy of the notebooks. Imports no numeric code (numpy, numba, matplotlib)."""
