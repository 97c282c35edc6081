"""User optimizers written against the plugin contract (docs/plugins.md).

``mu_lambda``: a self-contained (mu + lambda) evolution strategy; ``pymoo_adapter``: pymoo's
NSGA-II, SMS-EMOA or MOEA/D through the same contract (needs the ``peers`` extra).  From the
repository's root they are named ``examples.plugins.mu_lambda:optimize`` and
``examples.plugins.pymoo_adapter:optimize``.
"""
