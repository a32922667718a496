"""Scenarios: typed, validated, immutable descriptions of a run (a package).

A scenario is a YAML mapping (built-in ones in this package's data folder
``builtin/``; ``paper.yaml`` shows every section). Modules:

- ``schema.py``: the typed schema, one frozen pydantic model per section, and every default;
- ``leader.py``, ``comms.py``, ``plant.py``, ``recovery.py``, ``safety.py``: the
  sections the schema imports (the leader's path and its deviation from the plan, the
  links and channels, the truth plant, recovery, the safety filter);
- ``types.py``: the checked field types the schema is written in;
- ``messages.py``: the translation of the library's errors into ``ScenarioError``
  (sim/errors.py: ``<dotted field path>: <what is allowed>``);
- ``files.py``: finding and reading files, ``base:`` merging;
- ``formations.py``: formation generators and generated communication graphs;
- ``rules.py``: cross-field rules, generated followers, the switching schedule
  (``channel_rules.py`` for the channels, ``bounds.py`` for the size of the work);
- ``build.py``: the ``Scenario`` object, ``build_scenario`` and ``load_scenario``;
- ``settings.py``: settings by dotted path (``auvswarm sweep --vary``).

``followers`` is either Table II's explicit list or a generator mapping
``{formation: {shape, n, spacing, ...}, initial: {spread, seed, theta, psi}}``
(sim/scenario/formations.py; see ``sim/scenario/builtin/swarm-100.yaml``), and a graph of
``topology.graphs`` either ``{leader, edges}`` or ``{generator: chain|ring|nearest, k,
leader}``.
"""

from auvswarm.sim.scenario.build import Scenario, build_scenario, load_scenario
from auvswarm.sim.scenario.files import list_scenarios
from auvswarm.sim.scenario.settings import check_setting_path

__all__ = ["Scenario", "build_scenario", "check_setting_path", "list_scenarios", "load_scenario"]
