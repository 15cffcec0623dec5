"""The Thermal component (components/thermal/) against closed forms."""
import math
import re

import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from components.environment.model import Environment
from components.orbit import EARTH_RADIUS
from components.sun import SOLAR_IRRADIANCE, SunGeometry
from components.thermal.earth import earth_view_factor
from components.thermal.loads import absorbed_fluxes
from components.thermal.model import Thermal
from components.thermal.network import ThroughThicknessNetwork
from components.thermal.params import STEFAN_BOLTZMANN, ThermalParams

LEO_RADIUS = EARTH_RADIUS + 500e3
ENVIRONMENT_OUTPUTS = ("sun_x", "sun_y", "sun_z", "shadow_factor", "orbit_radius", "orbit_rate")
# a plate alone in sunlight: no Earth, equal faces, a core so conductive it is isothermal
# (δT = q / G ~ 6e-4 K, which moves the mean temperature by ~(δT / T)² ~ 1e-12 relative)
ISOTHERMAL = dict(top_absorptance=0.9, top_emissivity=0.8, bottom_emissivity=0.8,
                  earth_infrared_flux=0.0, earth_albedo=0.0, core_conductance=1e6)


def _coupled(thermal: Thermal, env: Environment) -> None:
    thermal.set_inputs(**env.outputs(ENVIRONMENT_OUTPUTS))


def _run(thermal: Thermal, env: Environment, steps: int, h: float, k0: int = 0) -> None:
    """Gauss–Seidel: the Environment steps first, the Thermal then sees its new outputs."""
    for k in range(k0, k0 + steps):
        env.step(k * h, h)
        _coupled(thermal, env)
        thermal.step(k * h, h)


def _initialized(env: Environment, **parameters) -> Thermal:
    env.initialize(0.0)
    thermal = Thermal(**parameters)
    _coupled(thermal, env)
    thermal.initialize(0.0)
    return thermal


def test_isothermal_plate_in_full_sun_reaches_radiative_equilibrium():
    """α S = 2 ε σ T⁴: T = (α S / (2 ε σ))^¼ for a plate lit on one face, emitting from both."""
    expected = (0.9 * SOLAR_IRRADIANCE / (2 * 0.8 * STEFAN_BOLTZMANN)) ** 0.25
    thermal = Thermal(initial_temperatures="steady", **ISOTHERMAL)
    thermal.set_inputs(orbit_radius=LEO_RADIUS)          # Sun at the zenith (default inputs)
    thermal.initialize(0.0)
    out = thermal.outputs()
    mean = 0.5 * (out["temperature_top"] + out["temperature_bottom"])
    # isothermal to (δT / T)² ~ 1e-12 (see ISOTHERMAL), Newton converged to 1e-12 relative
    assert math.isclose(mean, expected, rel_tol=1e-10), f"T = {mean} K, closed form {expected} K"
    assert 0.0 < out["temperature_difference"] < 1e-3, "the lit top is warmer by q / G"


def test_time_integration_settles_on_the_radiative_equilibrium():
    """TR-BDF2's fixed point is f(T) = 0: 40 time constants of 10 s steps from 250 K."""
    params = ThermalParams(**ISOTHERMAL)
    network = ThroughThicknessNetwork(params)
    q = (0.9 * SOLAR_IRRADIANCE, 0.0)
    T = (250.0,) * network.n_nodes
    for _ in range(2000):
        T, _, _ = network.step(T, 10.0, (q, q, q))
    expected = (0.9 * SOLAR_IRRADIANCE / (2 * 0.8 * STEFAN_BOLTZMANN)) ** 0.25
    # the transient left after 40 τ is e^-40 ~ 4e-18: only the isothermal error of 1e-12 stays
    assert math.isclose(0.5 * (T[0] + T[-1]), expected, rel_tol=1e-10), f"T = {T} K"


def _relaxation(T0, q, h, steps, params):
    """The mean of the skin temperatures [K] over ``steps`` steps of ``h`` [s] under q on the
    top face, from ``T0`` (one temperature per node, or one for all)."""
    network = ThroughThicknessNetwork(params)
    T = tuple(T0) if isinstance(T0, tuple) else (T0,) * network.n_nodes
    history = [0.5 * (T[0] + T[-1])]
    for _ in range(steps):
        T, _, _ = network.step(T, h, ((q, 0.0),) * 3)
        history.append(0.5 * (T[0] + T[-1]))
    return history


def test_one_node_relaxes_with_its_linearised_radiative_time_constant():
    """δT(t) = δT0 exp(−t/τ), τ = C / (4 σ (ε_top + ε_bottom) T_eq³), for a small δT0 added
    to every node of the (isothermal to 6e-4 K) equilibrium."""
    params = ThermalParams(core_layers=0, **ISOTHERMAL)
    q = 0.9 * SOLAR_IRRADIANCE
    T_eq = (q / (1.6 * STEFAN_BOLTZMANN)) ** 0.25
    tau = params.heat_capacity / (4 * STEFAN_BOLTZMANN * 1.6 * T_eq ** 3)
    equilibrium = ThroughThicknessNetwork(params).steady_state((q, 0.0))
    steps_per_tau = 200
    history = _relaxation(tuple(t + 0.01 for t in equilibrium), q, tau / steps_per_tau,
                          3 * steps_per_tau, params)
    for k in (1, 2, 3):
        ratio = (history[k * steps_per_tau] - 0.5 * (equilibrium[0] + equilibrium[-1])) / 0.01
        # the nonlinearity shifts the rate by ~1.5 δT/T = 4e-5 and TR-BDF2's global error is
        # ~(h/τ)²/10 = 3e-6: 1e-4 relative
        assert math.isclose(ratio, math.exp(-k), rel_tol=1e-4), f"t = {k} τ: {ratio}"
    assert 300.0 < tau < 310.0, f"tau = {tau} s: 4.4 kJ/(m2 K) emitting 1.6 σ T^4 at 341 K"


def test_large_relaxation_converges_at_second_order_to_the_exact_solution():
    """C dT/dt = q − k T⁴ (k = σ Σε, a = (q/k)^¼) integrates exactly to
    (k/C) t = P(T) − P(T0), P(T) = [ln((T+a)/(T−a)) + 2 atan(T/a)] / (4 a³); from 450 K."""
    params = ThermalParams(core_layers=0, **ISOTHERMAL)
    q, k, C = 0.9 * SOLAR_IRRADIANCE, 1.6 * STEFAN_BOLTZMANN, params.heat_capacity
    a = (q / k) ** 0.25
    P = lambda T: (math.log((T + a) / (T - a)) + 2 * math.atan(T / a)) / (4 * a ** 3)
    t_end = 600.0                                         # two time constants
    exact = brentq(lambda T: P(T) - P(450.0) - k / C * t_end, a + 1e-6, 450.0, xtol=1e-12)
    errors = [abs(_relaxation(450.0, q, t_end / n, n, params)[-1] - exact) for n in (50, 100, 200)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    # TR-BDF2 is second order: halving h divides the error by ~4 (order within 0.1 of 2)
    assert all(abs(p - 2.0) < 0.1 for p in orders), f"observed orders {orders}, errors {errors}"


def test_series_core_layers_keep_the_conductance():
    """In a steady state the flux through the core, ε_b σ T_b⁴ (the bottom absorbs nothing),
    equals G (T_top − T_bottom) whatever the number of slices."""
    for layers in (0, 1, 3):
        params = ThermalParams(core_layers=layers, core_conductance=5.0)
        T = ThroughThicknessNetwork(params).steady_state((1000.0, 0.0))
        through = params.bottom_emissivity * STEFAN_BOLTZMANN * T[-1] ** 4
        # Newton converged to 1e-12 relative on T ~ 400 K; δT ~ 10 K: 1e-9 relative
        assert math.isclose(5.0 * (T[0] - T[-1]), through, rel_tol=1e-9), f"{layers} layers"


def test_heat_balance_closes_over_an_orbit():
    """E_absorbed = E_emitted + E_stored over one LEO orbit with eclipse, penumbra and a tilt:
    the fluxes are summed with the integrator's own weights, so the balance holds to the
    Newton residual (1e-12 relative per stage) and rounding (~1e-14): 1e-9."""
    env = Environment(shadow_model="conical", beta_angle=0.3)
    thermal = _initialized(env, max_substep=5.0)
    thermal.set_inputs(roll=0.05, pitch=-0.1, yaw=0.2)
    h = 20.0
    _run(thermal, env, math.ceil(env.orbit.period / h), h)
    out = thermal.outputs()
    imbalance = out["energy_absorbed"] - out["energy_emitted"] - out["energy_stored"]
    assert abs(imbalance) < 1e-9 * out["energy_absorbed"], \
        f"imbalance {imbalance} J/m2 of {out['energy_absorbed']} J/m2 absorbed"
    assert abs(out["energy_stored"]) < 0.01 * out["energy_absorbed"], "nearly periodic"


def test_periodic_initial_state_repeats_after_one_orbit():
    """The co-simulation from the periodic state returns to it after one orbit, up to the
    difference between the shooting (exact fluxes at each stage) and the run (fluxes ramped
    linearly over each 10 s step): the run spreads the eclipse entry and exit over one step,
    an energy error up to q h / 2 = 117 W/m2 × 10 s / 2 on the bottom skin (C ≈ 1.9 kJ/(m2 K)),
    up to 0.3 K at the entry, partly undone at the exit: 0.2 K. A steady start is 75 K off."""
    steps = 568
    for initial, low, high in (("periodic", 0.0, 0.2), ("steady", 10.0, math.inf)):
        env = Environment()
        thermal = _initialized(env, initial_temperatures=initial)
        start = thermal.outputs()
        _run(thermal, env, steps, env.orbit.period / steps)
        end = thermal.outputs()
        for name in ("temperature_top", "temperature_bottom"):
            change = abs(end[name] - start[name])
            assert low <= change < high, f"{initial}: {name} {start[name]} -> {end[name]} K"


def test_state_restores_a_step_bit_for_bit():
    env = Environment(shadow_model="conical")
    thermal = _initialized(env, max_substep=3.0)
    _run(thermal, env, 3, 7.0)
    saved_env, saved = env.get_state(), thermal.get_state()
    _run(thermal, env, 2, 7.0, k0=3)
    first = thermal.outputs()
    thermal.set_inputs(shadow_factor=0.2)                  # disturb, then roll back
    thermal.step(35.0, 7.0)
    env.set_state(saved_env)
    thermal.set_state(saved)
    _run(thermal, env, 2, 7.0, k0=3)
    assert thermal.outputs() == first, "a restored state must repeat the steps exactly"


def test_absorbed_fluxes_of_the_attitude_and_the_sun():
    params = ThermalParams()
    s, a = params.solar_irradiance, params.earth_albedo
    nadir_factor = (EARTH_RADIUS / LEO_RADIUS) ** 2
    earth = nadir_factor * (params.bottom_emissivity * params.earth_infrared_flux
                            + params.bottom_absorptance * a * s)
    top, bottom = absorbed_fluxes(params, (0.0, 0.0, -1.0), 1.0, (0.0, 0.0, 0.0), LEO_RADIUS)
    # one product each, against the same products: a few ulps
    assert math.isclose(top, params.top_absorptance * s, rel_tol=1e-14), "Sun at the zenith"
    assert math.isclose(bottom, earth, rel_tol=1e-14), "nadir face: IR and noon albedo"
    # pitched by 0.4 rad the top face (normal 0.4 rad from the zenith) just sees the limb at LEO
    pitched, _ = absorbed_fluxes(params, (0.0, 0.0, -1.0), 0.5, (0.0, 0.4, 0.0), LEO_RADIUS)
    limb = earth_view_factor(-math.cos(0.4), LEO_RADIUS) * (
        params.top_emissivity * params.earth_infrared_flux + params.top_absorptance * a * s)
    assert 0.0 < limb < 0.01, "a sliver of the Earth beyond 90 deg + 22 deg from the normal"
    assert math.isclose(pitched, 0.5 * params.top_absorptance * s * math.cos(0.4) + limb,
                        rel_tol=1e-14), "cosine law and shadow factor on the top face"
    # the Sun below the horizon (on the nadir side): direct on the bottom, no albedo
    sun = SunGeometry(0.0).sun_vector_O(2.0)
    top, bottom = absorbed_fluxes(params, sun, 1.0, (0.0, 0.0, 0.0), LEO_RADIUS)
    assert top == 0.0, "the top sees neither the Sun nor the Earth"
    expected = (params.bottom_absorptance * s * (-math.cos(2.0))
                + nadir_factor * params.bottom_emissivity * params.earth_infrared_flux)
    assert math.isclose(bottom, expected, rel_tol=1e-14), "Sun on the bottom, night below"


def _view_factor_by_quadrature(tilt, orbit_radius):
    """(1/π) ∫ max(0, n̂·d̂) dΩ over the Earth's disc, the azimuth integral in closed form."""
    b = math.asin(EARTH_RADIUS / orbit_radius)

    def ring(theta):
        A, B = math.sin(tilt) * math.sin(theta), math.cos(tilt) * math.cos(theta)
        if B >= A:
            return 2 * math.pi * B * math.sin(theta)
        if B <= -A:
            return 0.0
        phi = math.acos(-B / A)
        return 2 * (B * phi + A * math.sin(phi)) * math.sin(theta)

    return quad(ring, 0.0, b, epsabs=1e-15, epsrel=1e-13, limit=200)[0] / math.pi


@pytest.mark.parametrize("orbit_radius", [LEO_RADIUS, 42164.17e3])
def test_earth_view_factor_against_quadrature(orbit_radius):
    assert math.isclose(earth_view_factor(1.0, orbit_radius),
                        (EARTH_RADIUS / orbit_radius) ** 2, rel_tol=1e-14), "facing nadir"
    for tilt in (0.3, 1.0, 1.4, math.pi / 2, 1.8, 2.2, 2.8, math.pi):
        closed = earth_view_factor(math.cos(tilt), orbit_radius)
        # quad to 1e-13 relative; the closed form's cancellation near the horizon costs
        # ~1e-13 absolute of F ~ 1e-6 there: 1e-12 absolute
        assert abs(closed - _view_factor_by_quadrature(tilt, orbit_radius)) < 1e-12, \
            f"tilt {tilt} rad: {closed}"


def test_bad_parameters_are_rejected_naming_the_value():
    for name, value, text in (("top_absorptance", -0.1, "must be in [0, 1]"),
                              ("bottom_emissivity", -0.5, "must be in [0.001, 1]"),
                              ("core_conductance", 0.0, "W/(m2 K): must be in (0, 1e+06]"),
                              ("core_conductance", -3.0, "W/(m2 K): must be in (0, 1e+06]"),
                              ("core_layers", -1, "must be in [0, 100]"),
                              # beyond these the solves divided by zero or took minutes
                              ("core_conductance", 1e30, "W/(m2 K): must be in (0, 1e+06]"),
                              ("top_emissivity", 1e-300, "must be in [0.001, 1]"),
                              ("core_layers", 10 ** 8, "must be in [0, 100]")):
        with pytest.raises(ValueError, match=f"{name} = {re.escape(repr(value))}( |: )"
                                             f"{re.escape(text)}"):
            Thermal(**{name: value})
    with pytest.raises(ValueError, match=r"beta_angle = 1\.7 rad: must be in "
                                         r"\[-1\.5707963267948966, 1\.5707963267948966\]"):
        Environment(beta_angle=1.7)
    with pytest.raises(ValueError, match="initial_temperatures = 'cold'"):
        Thermal(initial_temperatures="cold")


def test_bad_inputs_are_rejected_naming_the_value():
    thermal = Thermal(initial_temperatures="steady")
    thermal.set_inputs(orbit_radius=LEO_RADIUS)
    thermal.initialize(0.0)
    thermal.set_inputs(shadow_factor=1.5)
    with pytest.raises(ValueError, match="shadow_factor = 1.5"):
        thermal.step(0.0, 1.0)
    thermal.set_inputs(shadow_factor=1.0, sun_x=1.0)
    with pytest.raises(ValueError, match="not a unit vector"):
        thermal.step(0.0, 1.0)
    unset = Thermal()
    unset.set_inputs(orbit_radius=LEO_RADIUS)
    with pytest.raises(ValueError, match="orbit_rate = 0.0 rad/s"):
        unset.initialize(0.0)


def test_the_thermal_package_imports_no_other_component():
    """components/thermal/ may use the shared root modules only (ports, frames, sun, ...)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "components"
    packages = {p.name for p in root.iterdir()
                if p.is_dir() and (p / "__init__.py").exists()} - {"thermal"}
    paths = list((root / "thermal").glob("*.py"))
    assert len(paths) >= 6, f"the thermal package's modules: {paths}"
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                parts = name.split(".")
                assert not (parts[0] == "components" and len(parts) > 1
                            and parts[1] in packages), f"{path} imports {name}"
