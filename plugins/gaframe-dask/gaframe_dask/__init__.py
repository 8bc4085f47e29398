"""Evaluation on a Dask cluster, as a gaframe plugin."""
