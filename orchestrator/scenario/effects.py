"""Keys that would have no effect, refused with the reason (issue 22): a scenario that sets a
key is asking for its effect, and a run that ignores it answers another question without a
word.

- A key of a section that sets one component's parameters and nothing else
  (``registry.COMPONENT_SECTIONS``: ``[heat_balance]`` the Thermal's, ``[radiation]`` the
  Structure's radiation pressure) given where no such component runs: the statics, or a
  system without it (the paper's has no Thermal);
- a key that acts only while another has a value (``registry.ACTIVE_WHEN``: the optical
  fractions while ``radiation.pressure`` is off);
- a parameter value that acts through inputs nothing feeds (``ComponentEntry.needs``: the
  radiation pressure on with the Structure's Sun inputs unconnected — the force is exactly 0
  — or some of them, on their start values) is refused where the system is described
  (``structure.describe``).
"""
from __future__ import annotations

from typing import Any, Iterable

from components.ports import shown
from orchestrator.safety.errors import BadInput
from orchestrator.scenario import registry


def check_effects(scenario: Any, given: Iterable[str]) -> None:
    """BadInput naming the first of the ``given`` keys (set in the file, by ``--set`` or by
    the sweep) that would have no effect in the validated ``scenario`` (or sweep point)."""
    v, where = scenario.values, f"{scenario.path}: "
    present = ({e.entry.name for e in scenario.structure().elements.values() if e.entry}
               if scenario.dynamic else set())
    for key in sorted(given):
        section = key.split(".")[0]
        owner = registry.COMPONENT_SECTIONS.get(section)
        if owner and owner not in present:
            raise BadInput(f"{where}{key} = {shown(v.get(key))}: has no effect: "
                           f"{_absent(owner, section, scenario)}")
        condition = registry.ACTIVE_WHEN.get(key)
        if condition and v.get(condition[0]) != condition[1]:
            raise BadInput(f"{where}{key} = {shown(v.get(key))}: has no effect while "
                           f"{condition[0]} = {v.get(condition[0])!r} (it acts only when "
                           f"{condition[0]} = {condition[1]!r})")


def _absent(owner: str, section: str, scenario: Any) -> str:
    """Why the component ``owner`` that reads ``[section]`` does not run."""
    if not scenario.dynamic:
        return (f"only a simulation's {owner} component reads [{section}], and this is "
                f"scenario.kind = {scenario.kind!r}")
    preset = scenario.values.get("system.preset", "paper")
    if owner in registry.PRESETS[preset][0]:
        replaced = (scenario.values.get("system.components") or {}).get(owner)
        return (f"the {preset!r} preset's {owner} is replaced by {shown(replaced)} "
                f"(system.components), which does not read [{section}]")
    presets = [name for name, (components, _) in registry.PRESETS.items()
               if owner in components]
    return (f"the system has no {owner} component (system.preset = {preset!r}; "
            f"{', '.join(repr(p) for p in presets) or 'no preset'} has one, or add it with "
            f"[system] components)")


def check_needs(elements: dict, connections: Iterable, where: str) -> None:
    """BadInput when a component's parameter has a value that acts through inputs
    (``ComponentEntry.needs``) that no connection feeds, naming its scenario key."""
    fed = {c.target for c in connections}
    for name, element in elements.items():
        if element.entry is None:
            continue
        for parameter, (value, inputs) in element.entry.needs.items():
            if element.parameters.get(parameter) != value:
                continue
            missing = [i for i in inputs if f"{name}.{i}" not in fed]
            if missing:
                key = next((k for k, spec in element.entry.keys.items()
                            if spec.param == parameter),
                           f"system.parameters.{name}.{parameter}")
                what = ("has no effect: none of" if len(missing) == len(inputs) else
                        "would act on the start values of")
                raise BadInput(f"{where}{key} = {value!r}: {what} {name}'s inputs "
                               f"{', '.join(missing)}, which no connection feeds in this "
                               "system (system.preset = 'sun' connects them, or [system] "
                               "connections)")
