"""The README's interop figure: libcosim runs our exported fig19b archive for one orbit and
ends 9.1e-8 rad from our Jacobi run of it (measured 2026-12-16); the whole difference is the
start, where libcosim's 3 Jacobi passes leave the added-mass loop unsettled."""
from __future__ import annotations

import numpy as np
import pytest

from orchestrator.ssp.load import load_archive
from orchestrator.master.schemes import algorithm_for
from orchestrator.run.simulation import observers_for
from orchestrator.master.execution import Master
from orchestrator.cli import main

pytest.importorskip("libcosimpy", reason="libcosimpy (test extra) is not installed")
from tests.orchestrator.test_ssp import (ANGLES, FIG19B, FMU_DIR, JACOBI,  # noqa: E402
                                         LibcosimStart, libcosim_angles)

TORQUES = ("torque_x", "torque_y")      # the coupling torques on roll and pitch [N m]


class OurStart(Master):
    """Our master, keeping the connection values it starts the first step from."""

    start: dict = {}

    def _initialize(self, exchange) -> None:
        super()._initialize(exchange)
        type(self).start = exchange.current["Structure"]


class LibcosimStartKept(LibcosimStart):
    start: dict = {}

    def _initialize(self, exchange) -> None:
        super()._initialize(exchange)
        type(self).start = exchange.current["Structure"]


def run(archive, master_class, settings):
    """``master_class`` on ``archive`` with ``settings`` (``--set``): angles [rad] (3, n)."""
    prepared = load_archive(archive, settings)
    s = prepared.settings
    try:
        algorithm = algorithm_for(s.algorithm, list(prepared.system.slaves), s.extrapolation,
                                  s.tolerance, s.max_iterations)
        result = master_class(prepared.system, algorithm, s.step, 0.0,
                              observers_for(prepared.system, s.fields_every)).run(s.t_end)
    finally:
        prepared.close()
    return np.array([result.records[f"Attitude.{a}"] for a in ANGLES])


@pytest.fixture(scope="module")
def one_orbit(tmp_path_factory):
    archive = tmp_path_factory.mktemp("orbit") / "fig19b.ssp"
    assert main(["export-ssp", str(FIG19B), "-o", str(archive), "--set", "simulation.orbits=1",
                 "--set", f"simulation.fmu_dir='{FMU_DIR}'"]) == 0
    ours = run(archive, OurStart, JACOBI)
    with_their_start = run(archive, LibcosimStartKept, JACOBI)
    steps = ours.shape[1] - 1
    assert steps == 1135, "one LEO orbit (5677 s) in steps of 5 s"
    iterative = run(archive, Master, ["simulation.algorithm=iterative"])
    return ours, with_their_start, libcosim_angles(archive, 5.0, steps), iterative


def test_libcosim_ends_one_orbit_9e_8_rad_from_our_jacobi(one_orbit):
    """9.1e-8 rad measured; the bounds only say "of that order" and far below the angles'
    size (4.6e-3 rad): the figure follows from the 1.9 % start defect, not from round-off."""
    ours, _, theirs, _ = one_orbit
    end = np.max(np.abs(theirs[:, -1] - ours[:, -1]))
    assert 4e-8 < end < 2e-7, f"{end:.3e} rad"
    assert end < 1e-4 * np.max(np.abs(ours))


def test_with_libcosims_start_our_jacobi_is_libcosims_to_round_off(one_orbit):
    """The same passes in the same order: measured equal to the last bit over the orbit."""
    _, with_their_start, theirs, _ = one_orbit
    difference = np.max(np.abs(theirs - with_their_start[:, 1:]))
    assert difference < 1e-13, f"{difference:.3e} rad"


def test_libcosims_three_passes_leave_the_coupling_torque_2_percent_from_settled(one_orbit):
    """The added-mass loop (attitude acceleration ↔ coupling torque) contracts by μ ≈ 0.14 per
    round trip; libcosim's 3 Jacobi passes and its read after exitInitializationMode make two
    round trips: μ² ≈ 1.9 % (torque_x: -4118 against the settled -4197 N m)."""
    for torque in TORQUES:
        settled, theirs = OurStart.start[torque], LibcosimStartKept.start[torque]
        defect = (theirs - settled) / settled
        assert -0.03 < defect < -0.01, f"{torque}: {theirs:.6g} against {settled:.6g} N m"


def test_jacobis_delay_puts_libcosim_1e_4_rad_from_our_iterative_master(one_orbit):
    """Measured 1.2e-4 rad after the orbit: the one-step delay on the connections, an O(h)
    error of the scheme (2.7 % of the angles), far above the start defect above."""
    _, _, theirs, iterative = one_orbit
    end = np.max(np.abs(theirs[:, -1] - iterative[:, -1]))
    assert 5e-5 < end < 3e-4, f"{end:.3e} rad"
