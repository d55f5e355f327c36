"""The views of an analysis: the Rerun recording and its blueprint, and how the viewer is started.

Nothing here imports rerun at package import time; `brec_inspect.views.rerun_recording` and
`brec_inspect.views.blueprint` do, and only the `view` command loads them.
"""
