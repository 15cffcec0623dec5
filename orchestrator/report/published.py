"""The numbers published in Ishimura & Higuchi (2007), for the reproduction report.

Copied from the project's transcription of the paper (``paper/published.toml`` of the shared
notes), so the report needs nothing outside this repository. SI units; the frequencies [Hz]
are the paper's undamped definition K φ = ω² M φ. Keys of ``PUBLISHED`` are the paper
scenario names (``scenarios/paper/<name>.toml``).
"""
from __future__ import annotations

from dataclasses import dataclass

from orchestrator.results.labels import NAMED
from orchestrator.results.records import AXES as ANGLES


@dataclass(frozen=True)
class Published:
    """One published value.

    quantity: a key of the summary's ``equilibrium``, a mode name of ``labels.NAMED``,
    ``max_abs_<axis>_rad`` / ``max_slack_count`` of a simulation, ``induced_<axis>_rad`` (its
    thermally induced angle, ``orchestrator.report.induced``), or one of the qualitative
    "slack_pattern" / "bending_vs_attitude" / "amplitude_trend"; value: number or the paper's
    words; source: where it is printed; bound: the paper gives an upper bound; note: why our
    number cannot or need not match (docs/physics.md), with {fields} the report fills in.
    """

    quantity: str
    value: float | str
    source: str
    bound: bool = False
    note: str = ""


TABLE1 = {                      # model parameters [SI]
    "bus_mass": 3.3e5, "panel_mass": 1.05e7,
    "panel_size_x": 1500.0, "panel_size_y": 1400.0,
    "core_height": 0.1, "skin_thickness": 0.5e-3, "subpanel_size": 100.0, "subpanels": (15, 14),
    "young_modulus": 70e9, "poisson_ratio": 0.3, "thermal_expansion": 2.3e-5,
    "tether_diameter": 2.8e-3, "tethers": (16, 15), "tether_vertical_length": 5.8e3,
    "tether_young_modulus": 70e9, "damping_ratio_first_mode": 0.005, "leo_altitude": 500e3,
}

KNIFE_EDGE = ("the slack set is on a knife edge (a few tethers slack by centimetres on a "
              "150 m deformation), so the frequencies that depend on the tethers move 10-20 % "
              "with tiny changes of the model; the maximum tension and the slack count are robust")
GEO_TENSION = ("impossible: at GEO all tethers together carry 3n² μ_r l_v = 29.6 N, so no "
               "single tether can carry 40 N; a consistent model gives about 4 N (a typo)")
# Notes of the dynamics: the report fills the {fields} from its runs (report.note_context)
_RATES = ("Table 2's rates (10 % of n) contradict Fig. 19's scale; the runs start at {rate} of n "
          "(docs/physics.md, scenarios/table2_literal_dynamics_leo.toml)")
_SCALING = (". The motion without δT is linear in the initial rates: it stays within "
            "±{bound} rad for rates up to {rates_within}")
LIBRATION_ALONE = ("without δT the whole motion is the libration that the initial rates excite ("
                   "{libration}). " + _RATES + _SCALING)
LIBRATION = ("each angle is its thermally induced part plus the libration that the initial "
             "rates excite, which the same run without δT ({reference}) shows alone ("
             "{libration}). " + _RATES)
LIBRATION_BOUND = LIBRATION + _SCALING
INDUCED = ("thermally induced: the largest |θ(t) − θ₀(t)| over the run, θ₀ the same run "
           "without δT ({reference})")
FIG17_INDUCED = ("Fig. 17 measures the induced motion by the largest angle over 10 orbits; ours "
                 "carries in every run the libration from the initial rates ({libration}), so "
                 "the trend is read on the thermally induced angle, the largest |θ − θ₀| "
                 "against the same run without δT ({reference}), per point in the table below")
PINNED = ("the paper prints no numbers for the pinned model, only that its modes are "
          "'very similar to those of Fig. 5': compared with Fig. 5's values")


def _frequencies(source: str, values: tuple[float, ...], note: str = "") -> tuple[Published, ...]:
    return tuple(Published(name, v, source, note=note) for name, v in zip(NAMED, values))


FIG05 = (0.46e-4, 2.53e-4, 3.00e-4, 61.67e-4, 62.12e-4)   # yaw, pitch, roll, bending 1, 2

PUBLISHED: dict[str, tuple[Published, ...]] = {
    "fig05_modes_leo": (
        Published("max_elongation_m", 0.50, "Sec. 3.1 ('within 50 cm')", bound=True),
        Published("max_tension_N", 35.0, "Sec. 3.1, Fig. 4"),
        Published("slack_count", 0, "Figs. 3a, 4"),
        *_frequencies("Fig. 5", FIG05),
    ),
    "fig06_modes_geo": (
        Published("max_elongation_m", 2.1e-3, "Sec. 3.1, Fig. 3b"),
        Published("slack_count", 0, "Fig. 3b"),
        *_frequencies("Fig. 6", (0.30e-5, 1.67e-5, 1.97e-5, 6.17e-3, 6.22e-3)),
    ),
    "fig07_diameter_sweep_leo": (
        Published("bending_vs_attitude", "bending reaches the order of the attitude "
                  "frequencies below d = 3e-4 m", "Sec. 3.2, Fig. 7"),
    ),
    "fig07_diameter_sweep_geo": (
        Published("bending_vs_attitude", "bending stays far above attitude over the whole "
                  "range", "Sec. 3.2, Fig. 7"),
    ),
    "fig08_modes_leo_thin": _frequencies("Fig. 8", (0.46e-4, 1.97e-4, 2.20e-4, 4.56e-4, 4.90e-4)),
    "fig09_modes_geo_thin": _frequencies("Fig. 9", (0.30e-5, 1.67e-5, 1.97e-5, 5.26e-4, 5.28e-4)),
    "fig12_modes_leo_thermal": (
        Published("max_tension_N", 177.0, "Sec. 4.1"),
        Published("slack_pattern", "many, at peripheral nodes", "Figs. 10-11"),
        *_frequencies("Fig. 12", (0.46e-4, 2.15e-4, 2.38e-4, 3.90e-4, 4.60e-4), KNIFE_EDGE),
    ),
    "fig15_modes_geo_thermal": (
        Published("max_tension_N", 40.0, "Sec. 4.1", note=GEO_TENSION),
        Published("slack_pattern", "almost all, except near the centre", "Figs. 13-14"),
        *_frequencies("Fig. 15", (0.30e-5, 1.66e-5, 1.96e-5, 16.49e-5, 17.41e-5)),
    ),
    "fig21_modes_leo_pinned_thermal": (
        Published("slack_count", 0, "Sec. 5.1, Fig. 21b"),
        *_frequencies("Sec. 5.1", FIG05, PINNED),
    ),
    "fig19a_dynamics_leo": tuple(
        Published(f"max_abs_{a}_rad", 0.01, "Fig. 19(a) ('within ±0.01 rad')", bound=True,
                  note=LIBRATION_ALONE) for a in ANGLES),
    "fig19b_dynamics_leo_thermal": (
        *(Published(f"max_abs_{a}_rad", "excited by the thermal input (Fig. 19(b) against "
                    "19(a))", "Fig. 19(b), Sec. 4.2", note=LIBRATION) for a in ANGLES),
        *(Published(f"induced_{a}_rad", "(i) induced by panel bending; (ii) divergent "
                    "tendencies, especially roll and yaw", "Sec. 4.2", note=INDUCED)
          for a in ANGLES),
        Published("max_slack_count", "most tethers slack", "Sec. 4.2"),
    ),
    "fig22_dynamics_leo_pinned_thermal": (
        *(Published(f"induced_{a}_rad", 0.002, "Sec. 5.2 ('thermally induced attitude motion "
                    "… within ±0.002 rad')", bound=True, note=INDUCED) for a in ANGLES),
        *(Published(f"max_abs_{a}_rad", 0.002, "Sec. 5.2's bound on the whole angle (Fig. 22)",
                    bound=True, note=LIBRATION_BOUND) for a in ANGLES),
        Published("max_slack_count", 0, "Sec. 5.2 (no slack in the modified model)"),
    ),
    "fig17_amplitude_sweep_leo": (
        Published("amplitude_trend", "the induced angle grows with the amplitude, up to "
                  "~0.01 rad at 1", "Fig. 17", note=FIG17_INDUCED),
    ),
}
