"""Semantic Registration engine: plain Python, no QGIS.

Every stage is a function here, usable from a notebook, a script or a Dask worker.
"""
