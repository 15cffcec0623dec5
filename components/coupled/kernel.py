"""The monolithic step of the panel and attitude rows of Eq. (2), compiled (docs/physics.md).

Per taut set the panel step gives the coupling torque affine in the attitude's end
acceleration, τ = τ₀ + T θ̈ (``panel_step.taut_affine_map``); the attitude rows are then three
nonlinear equations θ̈ = F(θ(θ̈), θ̇(θ̈), τ(θ̈) + τ_ext), solved by Newton
(``attitude.dynamics.coupled_attitude_acceleration``), and the taut set is iterated around
both. ``coupled_steps`` runs the whole time loop compiled.
"""
from __future__ import annotations

import numpy as np

from components.attitude.dynamics import DIVERGED, SINGULAR, coupled_attitude_acceleration
from components.kernel_cache import kernel
from components.newmark import correct, predict
from components.structure.panel_step import (MAX_SLACK_ITERATIONS, NOT_POSITIVE_DEFINITE,
                                             SETTLED, UNSETTLED, map_weights, step_end,
                                             step_start, taut_affine_map, taut_response)
from components.structure.step_data import StepData, energy_increments, panel_outputs
from components.structure.tethers import is_taut
from components.structure.woodbury import step_base

# status of a coupled step beyond the panel step's
ATTITUDE_SINGULAR, ATTITUDE_DIVERGED = 3, 4


@kernel
def coupled_panel_step(data: StepData, comps, d, v, a, h, load, base, members, r_cap, f_cap,
                       size, theta_p, rate_p, inertia, orbit_rate, theta_ddot, external):
    """One Newmark step of ``h`` [s] of the panel and attitude rows together.

    ``load`` [N]: the panel's end-of-step load without attitude terms; ``theta_p``,
    ``rate_p``: the attitude predictors [rad, rad/s]; ``theta_ddot``: the last θ̈ [rad/s²]
    (Newton's start); ``inertia``: the principal moments [kg m²]; ``external``: the torque
    [N m] on the attitude besides the panel's. Returns (d, v, a, base, members, r_cap, f_cap,
    size, θ̈, coupling torque [N m], status).
    """
    base, members, r_cap, f_cap, size = step_base(comps, base, members, r_cap, f_cap, size)
    comp = comps[base]
    start = step_start(data, comp, d, v, a, h, load, theta_p, rate_p)
    a_theta, torque = theta_ddot.copy(), np.zeros(3)
    taut = is_taut(start.w_p)
    for iteration in range(MAX_SLACK_ITERATIONS):
        taut_map, ok = taut_affine_map(data, comp, start, members, r_cap, f_cap, size, taut)
        members, r_cap, f_cap, size = taut_map.members, taut_map.r_cap, taut_map.f_cap, \
            taut_map.size
        if not ok:
            return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                    NOT_POSITIVE_DEFINITE)
        a_theta, status = coupled_attitude_acceleration(
            theta_p, rate_p, h, taut_map.tau0 + external, taut_map.t_matrix, inertia[0],
            inertia[1], inertia[2], orbit_rate, theta_ddot)
        if status == SINGULAR:
            return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                    ATTITUDE_SINGULAR)
        if status == DIVERGED:
            return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                    ATTITUDE_DIVERGED)
        torque = taut_map.tau0 + taut_map.t_matrix @ a_theta
        lam = map_weights(taut_map, a_theta)
        coef, acc_w, new_taut = taut_response(comp, start, taut_map, lam, h)
        settled = np.array_equal(new_taut, taut)
        if not settled and iteration < MAX_SLACK_ITERATIONS - 1:
            taut = new_taut
            continue
        d, v, a = step_end(data, comp, start, taut_map, lam, coef, acc_w, h)
        return (d, v, a, base, members, r_cap, f_cap, size, a_theta, torque,
                SETTLED if settled else UNSETTLED)
    return d, v, a, base, members, r_cap, f_cap, size, a_theta, torque, UNSETTLED


@kernel
def coupled_steps(data: StepData, outputs_data: StepData, comps, dt, substeps,
                  d, v, a, base, members, r_cap, f_cap, size, theta, inertia, orbit_rate,
                  delta_T, external, extra_load, energies, out_flat, out_theta, out_torque, out_unsettled,
                  out_energies):
    """The monolithic solve's time loop: ``delta_T.size − 1`` communication steps of
    ``substeps`` coupled sub-steps of ``dt`` [s] each (``data`` is the step data of ``dt``),
    δT [K] and the external torque [N m] ramped linearly from ``delta_T[j]``,
    ``external[j]`` to ``delta_T[j + 1]``, ``external[j + 1]`` over step j, the load
    f(δT) = f(0) + δT ∂f/∂δT (``StepData.load_rows``) plus ``extra_load`` [N, N m] (held: the
    radiation pressure's).

    ``theta`` (3, 3): θ [rad], θ̇ [rad/s], θ̈ [rad/s²] at the start. At the end of step j it
    records the Structure's flat outputs (``panel_outputs``) in ``out_flat[j]``, θ in
    ``out_theta[j]``, the coupling torque [N m] in ``out_torque[j]`` and the sub-steps that
    did not settle, counted from the start, in ``out_unsettled[j]``, and the dissipation and
    load work [J] since t0 (``energies`` at the start; ``step_data.energy_increments``) in
    ``out_energies[j]``. Returns (d, v, a,
    base, members, r_cap, f_cap, size, θ, steps done, status): a status other than SETTLED or
    UNSETTLED stops the loop at the failing step, with the state at its start."""
    unsettled = 0
    theta, energies = theta.copy(), energies.copy()
    torque, tidal, per_kelvin = np.zeros(3), data.load_rows[0], data.load_rows[1]
    load = tidal.copy()
    for j in range(delta_T.size - 1):
        start, end = delta_T[j], delta_T[j + 1]
        first, last = external[j], external[j + 1]
        previous = start
        for k in range(1, substeps + 1):
            delta = start + (end - start) * k / substeps
            load = tidal + delta * per_kelvin        # the energy's load: not the held one
            theta_p, rate_p = predict(theta[0], theta[1], theta[2], dt)
            (d1, v1, a1, base1, members1, r1, f1, size1, a_theta, torque,
             status) = coupled_panel_step(data, comps, d, v, a, dt, load + extra_load, base,
                                          members, r_cap, f_cap, size, theta_p, rate_p,
                                          inertia, orbit_rate, theta[2],
                                          first + (last - first) * k / substeps)
            if status != SETTLED and status != UNSETTLED:
                return d, v, a, base, members, r_cap, f_cap, size, theta, j, status
            unsettled += status == UNSETTLED
            dissipated, work = energy_increments(outputs_data, d, v, d1, v1, previous, delta)
            energies[0] += dissipated
            energies[1] += work
            previous = delta
            d, v, a, base, members, r_cap, f_cap, size = d1, v1, a1, base1, members1, r1, f1, \
                size1
            theta[0], theta[1] = correct(theta_p, rate_p, a_theta, dt)
            theta[2] = a_theta
        out_flat[j] = panel_outputs(outputs_data, d, v, a, theta[0], theta[1], load)
        out_theta[j] = theta
        out_torque[j] = torque
        out_unsettled[j] = unsettled
        out_energies[j] = energies
    return d, v, a, base, members, r_cap, f_cap, size, theta, delta_T.size - 1, SETTLED
