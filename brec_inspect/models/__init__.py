"""The three recognizers of the paper (β-, AANN- and S-Comparison) and the skill library that holds them.

    base.py          the protocol they share: fit(demonstrations) -> self, activity(stream) -> (T, skills)
    beta.py          β-Comparison (eq. 5, 8)       aann.py   AANN-Comparison (eq. 6)
    s_comparison.py  S-Comparison (Algorithm 1, eq. 7)
    nets.py          the batched trainer of their small networks (torch)
    library.py       SkillLibrary: train, save/load (.brec), score
    default_library.py  rebuilds the library shipped in the package (`make library`)
    defaults.py      the measured default hyper-parameters

Nothing is imported here, so `import brec_inspect.models.defaults` stays free of torch.
"""
