"""The measured default hyper-parameters, in a module that imports nothing heavy (the CLI shows them in
`--help` without loading torch or SciPy).

Measured with `.venv/bin/python -m bench.tune_recognizers`: trained on sample_logs/skills/*.csv, scored on
bench/accuracy.py's tuning tasks (the L- and Slalom-demonstrations simulated with another demonstrator,
and 8 composite tasks; 15,375 samples, never the reporting tasks), frame-wise arg-max accuracy with ±1 s
around true boundaries ignored:

    H    σ      S arg-max   α true / α best wrong   patterns   deepest |ρ|
    0    0.020  0.639       0.63 / 0.48             3728       55
    5    0.020  0.657       0.65 / 0.50             4515       55
    0    0.025  0.652       0.68 / 0.54             3184       57
    5    0.025  0.670       0.70 / 0.56             3694       58     <- default
    0    0.030  0.654       0.72 / 0.56             2779       58
    5    0.030  0.658       0.73 / 0.57             3107       58
    0    0.050  0.632       0.80 / 0.66             1782       64
    0    0.100  0.599       0.90 / 0.92              859       74
    0    0.200  0.628       0.98 / 0.98              483       88
    10   0.100  0.702       0.46 / 0.44            20000        1     (H >= d: no temporal patterns)

A large σ lets every element of a long pattern add almost d to δ, so long patterns of every skill match
any quiet stretch and α saturates near 1 for all skills (σ = 0.2: the true skill and the best wrong one
both average 0.98). A small σ makes one clearly different channel cost more than the others earn, which
is what tells FLW from FRW (their wall-side sensors differ by ≈0.4 in scaled units). σ = 0.025 with H = 5
is the best setting that keeps temporal patterns; H ≥ d (= 10 here) never extends a pattern, turning
S-Comparison into a nearest-neighbour on single events, a little more accurate but 5x slower and no longer
the paper's method. Recognition cost grows with the number of patterns.
"""

HIDDEN = 5
"""Hidden nodes of each β controller and AANN (paper §IV: "one hidden layer with five nodes")."""

EPOCHS = 100
"""Training epochs of the networks (paper §IV; "very similar results for 50, 150 and 200")."""

CREATION_THRESHOLD = 5.0
"""S-Comparison's H: a pattern is extended only if it matches the coming events better than half of a
perfect one-event match (d/2 for the Khepera's d = 10 channels). Measured above."""

ERROR_TOLERANCE = 0.025
"""S-Comparison's σ, in scaled units ([0, 1] per channel). Measured above."""

BETA_DISTANCES = ("actions", "turning")
"""How β-Comparison measures d(β(x_t), y_t): "actions", the mean absolute difference of all scaled action
channels, for any robot; "turning", the paper's eq. 8 (the difference in turning rate, right − left) where
the actions are a wheel pair named left/right, else the same as "actions"."""

BETA_DISTANCE = "actions"
"""The default. Eq. 8 depends on the action channels' names: the same log as a CSV with left/right columns
and as a bag with an unnamed two-element array would be scored by two different distances. Measured on
never-seen random domains of our simulator (`python -m bench.accuracy --randomized SEED --tasks 10`):
draw 9001 70.7 % / F1 0.49 with eq. 8, 73.8 % / 0.51 with "actions"; draw 4242 50.0 % / 0.48 and
53.6 % / 0.48. On the one nominal robot of `python -m bench.accuracy` eq. 8 is ahead (98.7 % / 0.87
against 97.7 % / 0.80): it was that robot's choice, and the default is chosen on the family
(docs/experiments.md, "β's distance")."""
