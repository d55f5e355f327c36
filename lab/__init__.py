"""The laboratory beside the product: the simulator that makes the sample logs and never-seen test tasks,
the builder of the default skill library, the paper's figures and the ROS copy writers.

Not installed with brec-inspect (the wheel holds `brec_inspect` only); the tests and the benchmarks import
it from the repository root (pytest's `pythonpath`, `python -m bench.NAME`).
"""
