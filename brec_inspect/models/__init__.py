"""The recognizers of the paper (β-, AANN- and S-Comparison) and the skill library that holds them.

    registry.py          the recognizers' names, titles and classes: the one list of them
    base.py              the protocol they share (fit, activity(stream, device=None), state arrays)
    beta.py              β-Comparison (eq. 5, 8)       aann.py   AANN-Comparison (eq. 6)
    s_comparison.py      S-Comparison (Algorithm 1, eq. 7)
    network_recognizer.py  what β and AANN share: one small net per skill, trained in one batched run
    net_weights.py       a trained network's weights and its forward pass (NumPy on the CPU, no torch)
    nets.py              the batched trainer of those networks (torch)
    library.py           SkillLibrary: train, score, merge
    brec_format.py       the .brec file: write, read, check
    training_params.py   TrainingParams, the hyper-parameters kept in the file
    channels.py          a stream's channels in a library's order
    default_library.py   rebuilds the library shipped in the package (`make library`)
    defaults.py          the measured default hyper-parameters

Nothing is imported here, so `import brec_inspect.models.defaults` (or `.registry`) stays free of torch.
"""
