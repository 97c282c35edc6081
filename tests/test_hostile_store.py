"""Issue 10, defects 1, 2 and 13: a store bound to the inputs that produced it.

Every run-table file carries its mission's fingerprint (protocol, resolved scenario, code); a
rerun from other inputs is refused with one line naming what changed, `--redo` recomputes
exactly the affected missions, a lost manifest is rebuilt from the files' own stamps, and a
file whose stamp does not hold is never kept.
"""


import pytest
from hostile import tiny

from pipeline.config import config_from_dict
from planner.world import ConfigError


def test_scenario_id_must_be_its_file_name(scenario_dir):
    """Defect 2: a copied scenario kept the id s1, so two missions shared one path."""
    s6 = scenario_dir / "s6.toml"
    s6.write_text((scenario_dir / "s1.toml").read_text().replace("goal_km = [9.0, 8.0, 0.0]",
                                                                 "goal_km = [9.0, 6.0, 0.0]"))
    with pytest.raises(ConfigError) as e:
        config_from_dict(tiny(scenarios=["s1", "s6"]), "c.toml")
    assert str(e.value) == f"{s6}: id: 's1' must equal the file's name 's6'"
    with pytest.raises(ConfigError, match="duplicate ids"):
        config_from_dict(tiny(scenarios=["s1", "s1"]), "c.toml")
