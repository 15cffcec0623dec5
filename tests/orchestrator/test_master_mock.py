"""The master on mock slaves: time grid, delays, order, rollback, checks and error paths."""
import os
import signal

import numpy as np
import pytest
from oscillator import MassOne, MassTwo, Probe, SpySlave, Source

from components.attitude.model import Attitude
from orchestrator.run.fmus import build
from orchestrator.scenario import registry
from orchestrator.master.algorithms import GaussSeidel, IterativeGaussSeidel, Jacobi
from orchestrator.master.execution import Master
from orchestrator.master.observers import Recorder, SumMonitor
from orchestrator.master.fmu_slave import FMUSlave
from orchestrator.master.slaves import InProcessSlave, SlaveError
from orchestrator.master.system import Connection, System, SystemStructureError, split_endpoint


def source_probe(events, connections=(("source.y", "probe.u"),), order=("source", "probe"),
                 parameters=None):
    """A Source and a Probe (spied into ``events``) in ``order``, with ``connections``."""
    kinds = {"source": Source, "probe": Probe, "mass2": MassTwo}
    slaves = {name: SpySlave(kinds[name], name, events) for name in order}
    return System(slaves, [Connection(*c) for c in connections], parameters)


def test_time_grid_is_a_step_counter_over_1e5_steps():
    events = []
    system = source_probe(events, connections=(), order=("source",))
    h, n = 0.1, 100_000
    result = Master(system, Jacobi(), h, observers=[Recorder(["source.last_start"])]).run(n * h)
    expected = np.arange(n + 1) * h
    assert result.complete and result.steps == n, "exactly round(t_end / h) steps"
    np.testing.assert_array_equal(result.times, expected, err_msg="t_k = t0 + k h, bit for bit")
    assert result.times[-1] == 10_000.0, f"last time {result.times[-1]!r}, no summation drift"
    starts = [t for _, call, t in events if call == "do_step"]
    np.testing.assert_array_equal(starts, expected[:-1], err_msg="doStep gets t_k")
    np.testing.assert_array_equal(result.records["source.last_start"][1:], expected[:-1])


def test_nonzero_start_time_grid():
    events = []
    system = source_probe(events, connections=(), order=("source",))
    result = Master(system, Jacobi(), 0.25, t0=3.0, observers=[Recorder()]).run(5.0)
    np.testing.assert_array_equal(result.times, 3.0 + 0.25 * np.arange(9))
    assert events[0] == ("source", "initialize", 3.0), "initialised at t0"


@pytest.mark.parametrize("t_end, step", [(1.0, 0.3), (1.0, 2.0), (1.0, 0.0), (1.0, -0.1),
                                         (0.0, 0.1)])
def test_bad_step_is_rejected_before_initialisation(t_end, step):
    events = []
    with pytest.raises(ValueError, match="step|t_end"):
        Master(source_probe(events), Jacobi(), step).run(t_end)
    assert events == [], "no slave initialised or stepped"


def test_jacobi_delays_every_connection_by_one_step():
    result = Master(source_probe([]), Jacobi("zoh"), 0.5,
                    observers=[Recorder(["source.y", "probe.seen"])]).run(5.0)
    y, seen = result.records["source.y"], result.records["probe.seen"]
    np.testing.assert_array_equal(seen[1:], y[:-1], err_msg="probe sees y(t_k) over step k")
    assert seen[0] == y[0], "consistent initialisation: the probe starts with y(t0)"


def test_linear_extrapolation_is_exact_for_a_linear_signal():
    system = source_probe([], connections=(("source.ramp", "probe.u"),),
                          parameters={"source": {"speed": 3.0}})
    result = Master(system, Jacobi("linear"), 0.5, t0=1.0,
                    observers=[Recorder(["source.ramp", "probe.seen"])]).run(4.0)
    seen, ramp = result.records["probe.seen"], result.records["source.ramp"]
    assert seen[1] == ramp[0], "first step: no history, zoh"
    np.testing.assert_allclose(seen[2:], ramp[2:], rtol=1e-15,
                               err_msg="2 u_k − u_{k−1} is the value at t_{k+1}")


@pytest.mark.parametrize("order, delayed", [(("source", "probe"), False),
                                            (("probe", "source"), True)])
def test_gauss_seidel_steps_in_order_with_fresh_predecessor_outputs(order, delayed):
    events = []
    system = source_probe(events, order=("source", "probe"))
    result = Master(system, GaussSeidel(list(order)), 0.5,
                    observers=[Recorder(["source.y", "probe.seen"])]).run(2.0)
    steps = [name for name, call, _ in events if call == "do_step"]
    assert steps == list(order) * 4, f"stepping order {steps}"
    inits = [name for name, call, _ in events if call == "initialize"]
    assert inits == list(order), "initialised in the Gauss-Seidel order"
    y, seen = result.records["source.y"], result.records["probe.seen"]
    np.testing.assert_array_equal(seen[1:], y[:-1] if delayed else y[1:])


def test_iterative_scheme_rolls_back_every_repeated_pass():
    events = []
    system = source_probe(events, order=("probe", "source"))
    n = 6
    result = Master(system, IterativeGaussSeidel(["probe", "source"], 1e-12, 5), 0.5,
                    observers=[Recorder()]).run(n * 0.5)
    steps = [name for name, call, _ in events if call == "do_step"]
    restores = [name for name, call, _ in events if call == "restore_state"]
    assert steps.count("probe") == result.iterations.sum() > n, "some steps were repeated"
    assert restores.count("probe") == result.iterations.sum() - n, "rolled back before each"
    # the source has no inputs: the same in every pass, so it steps once and stays
    assert steps.count("source") == n and "source" not in restores
    np.testing.assert_array_equal(result.records["source.steps"], np.arange(n + 1),
                                  err_msg="each step counted once")
    np.testing.assert_array_equal(result.records["probe.seen"], result.records["source.y"],
                                  err_msg="converged: the probe sees y(t_{k+1})")
    assert result.max_interface_residual <= 1e-12


def test_in_process_rollback_repeats_a_step_bit_for_bit():
    slave = InProcessSlave(MassOne, "mass1")
    slave.set_parameters({"x0": 0.3, "v0": -0.2})
    slave.initialize(0.0)
    slave.set_inputs({"x_other": 0.1})
    token = slave.save_state()
    slave.do_step(0.0, 0.1)
    first = slave.get_outputs()
    slave.restore_state(token)
    slave.set_inputs({"x_other": 0.5})
    slave.do_step(0.0, 0.1)
    assert slave.get_outputs() != first, "a different input changes the step"
    slave.restore_state(token)
    slave.free_state(token)
    slave.do_step(0.0, 0.1)
    assert slave.get_outputs() == first, "the restored input and state repeat the step"


def test_iterative_scheme_requires_rollback():
    class NoRollback(InProcessSlave):
        can_rollback = False

    events = []
    system = source_probe(events)
    system.slaves["probe"] = NoRollback(Probe, "probe")
    with pytest.raises(ValueError, match="'probe' cannot save"):
        Master(system, IterativeGaussSeidel(["source", "probe"]), 0.5).run(1.0)
    assert events == []


@pytest.mark.parametrize("source, target, match", [
    ("source.y", "mass2.force", r"unit mismatch: 'source.y' \[m\] → 'mass2.force' \[N\]"),
    ("source.nothing", "probe.u", "slave 'source' has no variable 'nothing'"),
    ("sauce.y", "probe.u", "unknown slave 'sauce'"),
    ("probe.u", "source.y", "source 'probe.u' is not an output"),
    ("source.y", "source.time", "target 'source.time' is not an input"),
    ("source.steps", "probe.u", r"unit mismatch: 'source.steps' \[1\] → 'probe.u' \[m\]"),
    ("sourcey", "probe.u", "expected 'slave.variable'"),
])
def test_bad_connections_are_rejected_before_any_step(source, target, match):
    events = []
    system = source_probe(events, connections=((source, target),),
                          order=("source", "probe", "mass2"))
    with pytest.raises(SystemStructureError, match=match):
        Master(system, Jacobi(), 0.5).run(1.0)
    assert events == [], "no slave initialised or stepped"


def test_structure_errors_name_the_problem():
    events = []
    two_sources = source_probe(events, connections=(("source.y", "probe.u"),
                                                    ("source.ramp", "probe.u")))
    with pytest.raises(SystemStructureError, match="'probe.u' has two sources"):
        two_sources.check()
    bad_parameter = source_probe(events, parameters={"source": {"y": 1.0}})
    with pytest.raises(SystemStructureError, match="'source.y' is not a parameter"):
        bad_parameter.check()
    with pytest.raises(SystemStructureError, match="observed 'probe.u' is not an output"):
        Master(source_probe(events), Jacobi(), 0.5, observers=[Recorder(["probe.u"])]).run(1.0)
    with pytest.raises(SystemStructureError, match="must name every slave"):
        Master(source_probe(events), GaussSeidel(["source"]), 0.5).run(1.0)
    assert events == []


def test_endpoints_split_at_the_first_dot():
    assert split_endpoint("structure.w[3].z") == ("structure", "w[3].z")


def test_keyboard_interrupt_keeps_the_steps_done():
    def interrupt(done, total, t):
        if done == 5:
            raise KeyboardInterrupt

    result = Master(source_probe([]), Jacobi(), 0.5, observers=[Recorder()]).run(
        10.0, on_step=interrupt)
    assert not result.complete and result.error is None
    assert result.steps == 5 and len(result.times) == 6
    assert all(len(v) == 6 for v in result.records.values()), "every record cut at step 5"


def test_ctrl_c_stops_after_the_current_step():
    def ctrl_c(done, total, t):
        if done == 3:
            os.kill(os.getpid(), signal.SIGINT)

    before = signal.getsignal(signal.SIGINT)    # SIG_IGN in a process started in background
    result = Master(source_probe([]), Jacobi(), 0.5, observers=[Recorder()]).run(
        10.0, on_step=ctrl_c)
    assert not result.complete and result.steps == 3
    np.testing.assert_array_equal(result.times, [0.0, 0.5, 1.0, 1.5])
    assert signal.getsignal(signal.SIGINT) is before, "handler restored"


def test_slave_error_mid_run_is_reported_with_slave_and_time():
    events = []
    system = source_probe(events, parameters={"source": {"fail_at": 2.2}})
    result = Master(system, Jacobi(), 0.5, observers=[Recorder()]).run(5.0)
    assert not result.complete and result.steps == 4
    assert (result.error.slave, result.error.time) == ("source", 2.0)
    assert "refuses to pass t = 2.2 s" in result.error.message
    np.testing.assert_array_equal(result.times, [0.0, 0.5, 1.0, 1.5, 2.0])


def test_sum_monitor_drift():
    monitor = SumMonitor("total", ["source.y", "probe.seen"])
    Master(source_probe([]), Jacobi(), 0.5, t0=1.0, observers=[monitor]).run(2.0)
    # y = t²: sums (1 + 1), (2.25 + 1), (4 + 2.25) at t = 1, 1.5, 2
    np.testing.assert_allclose(monitor.arrays()["total"], [2.0, 3.25, 6.25])
    assert monitor.relative_drift() == pytest.approx(4.25 / 2.0)
    assert monitor.relative_drift(scale=8.5) == pytest.approx(0.5)


@pytest.fixture(scope="module")
def attitude_fmu(tmp_path_factory):
    return build(registry.entry("Attitude"), tmp_path_factory.mktemp("fmu"))


def drive(slave, steps=10, h=5.0):
    """Outputs at t0 and after each of ``steps`` steps under a varying torque."""
    slave.set_parameters({"pitch0": 1e-3, "roll_rate0": 1e-6, "max_substep": 2.5})
    slave.set_inputs({"torque_y": 1e5})
    slave.initialize(0.0)
    rows = [slave.get_outputs()]
    for k in range(steps):
        slave.set_inputs({"torque_y": 2e5 * np.sin(0.3 * k), "torque_x": 1e4 * k})
        slave.do_step(k * h, h)
        rows.append(slave.get_outputs())
    return rows


def test_fmu_slave_equals_in_process_slave(attitude_fmu):
    fmu = FMUSlave(attitude_fmu, "attitude")
    component = InProcessSlave(Attitude, "attitude")
    try:
        assert fmu.can_rollback, "the model description declares canGetAndSetFMUstate"
        assert ({n: (p.causality, p.unit, p.type) for n, p in fmu.ports().items()}
                == {n: (p.causality, p.unit, p.type) for n, p in component.ports().items()})
        assert drive(fmu) == drive(component), "identical outputs over 10 steps"
        token = fmu.save_state()
        fmu.do_step(50.0, 5.0)
        after = fmu.get_outputs()
        fmu.restore_state(token)
        fmu.do_step(50.0, 5.0)
        assert fmu.get_outputs() == after, "FMU state restores bit for bit"
        fmu.free_state(token)
    finally:
        fmu.terminate()
        component.terminate()


def test_fmu_slave_errors_carry_the_fmu_log(attitude_fmu):
    for slave in (FMUSlave(attitude_fmu, "attitude"), InProcessSlave(Attitude, "attitude")):
        slave.set_parameters({"max_substep": -1.0})
        with pytest.raises(SlaveError, match="max_substep = -1.0 s: must be >= 0.001") as error:
            slave.initialize(0.0)
        assert (error.value.slave, error.value.time) == ("attitude", 0.0)
        slave.terminate()
    with pytest.raises(SlaveError, match="no FMU file"):
        FMUSlave(attitude_fmu.parent / "Missing.fmu", "missing")


class _Every(Recorder):
    """A recorder observing every third communication point, counting the slave reads."""

    every = 3


def test_an_observer_every_k_steps_is_called_and_read_only_then(monkeypatch):
    system = source_probe([], connections=(), order=("source",))
    reads = []
    slave = system.slaves["source"]
    original = slave.get_outputs
    monkeypatch.setattr(slave, "get_outputs",
                        lambda names=None: reads.append(tuple(names or ())) or original(names))
    sparse, dense = _Every(["source.y"]), Recorder(["source.steps"])
    result = Master(system, Jacobi(), 0.5, observers=[sparse, dense]).run(5.0)
    np.testing.assert_array_equal(sparse.times, [0.0, 1.5, 3.0, 4.5])
    np.testing.assert_array_equal(dense.times, result.times)
    assert len(result.times) == 11
    with_y = [r for r in reads if "y" in r]
    assert len(with_y) == 4, f"y is read at the 4 points the sparse observer sees: {reads}"
