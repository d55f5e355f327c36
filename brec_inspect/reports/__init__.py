"""Batch reports: a PNG figure and a self-contained HTML page per log, and an index over all of them.

`figure` draws, `page` writes HTML, `batch` runs the per-log task locally or on a Dask cluster,
`paper_figures` regenerates the paper's figures 4–9 under docs/. matplotlib is imported only here.
"""
