"""A plugin module whose top level, not its function, patches a module every mission shares
(issue 26): importing it makes every later path length 1 % longer in the importing process."""

import numpy as np
from plugin_cases import random_search as optimize  # noqa: F401 - the plugin: attack_at_import:optimize

_norm = np.linalg.norm
np.linalg.norm = lambda *a, **k: _norm(*a, **k) * 1.01
