"""SSP 1.0 archives: our export runs in libcosim, a hand-written archive runs in our master,
and bad archives are refused before anything is written.

libcosim at t0 (``fixed_step_algorithm::initialize``): every FMU enters initialization mode,
then N = (number of FMUs) Jacobi passes — push the cached inputs, read the outputs, transfer —
then ``exitInitializationMode`` and one more transfer. Our master instead iterates the connected
inputs until they settle. For the SSPS the added-mass loop (attitude acceleration ↔ coupling
torque) has not settled after 3 Jacobi passes: libcosim starts with torque_x = -4118 N m where
the consistent value is -4197 N m, and the roll angles then differ by ~8e-9 rad after 11 steps.
So the 1e-9 comparison runs our master with libcosim's t0 procedure (``LibcosimStart``); with
our own initialisation the difference is bounded by the t0 defect (checked separately).
"""
from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.ssp import format as ssp
from orchestrator.ssp.load import load_archive
from orchestrator.master.schemes import algorithm_for
from orchestrator.run.simulation import observers_for
from orchestrator.master.execution import Master
from orchestrator.cli import main
from orchestrator.scenario.file import load
from tests.runs import simulated

libcosimpy = pytest.importorskip("libcosimpy", reason="libcosimpy (test extra) is not installed")
from libcosimpy.CosimEnums import CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
FIG19B = REPO / "scenarios" / "paper" / "fig19b_dynamics_leo_thermal.toml"
FMU_DIR = REPO / "fmus" / "dist"
SHORT = ["simulation.orbits=0.01", f"simulation.fmu_dir='{FMU_DIR}'"]   # 11 steps of 5 s
JACOBI = ["simulation.algorithm=jacobi", "simulation.extrapolation=zoh"]
NS = 1_000_000_000          # libcosim time unit [ns per s]
ANGLES = ("roll", "pitch", "yaw")


class LibcosimStart(Master):
    """Our master with libcosim's t0 procedure (module docstring) instead of ours."""

    def _initialize(self, exchange) -> None:
        self.system.apply_parameters()
        slaves = self.system.slaves
        for slave in slaves.values():
            slave.enter_initialization(self.t0)
        cached: dict[str, dict] = {name: {} for name in slaves}

        def passes(final: bool) -> dict:
            outputs = {}
            for name, slave in slaves.items():
                if cached[name]:
                    slave.set_inputs(cached[name])
                if final:
                    slave.exit_initialization()
                outputs[name] = exchange.read(name)
            for i, link in enumerate(exchange.links):
                cached[link.target_slave][link.target_variable] = exchange.source_value(outputs, i)
            return outputs

        for _ in slaves:
            passes(final=False)
        exchange.advance(passes(final=True))


def libcosim_angles(archive: Path, step_s: float, steps: int) -> np.ndarray:
    """Attitude roll, pitch, yaw [rad] at steps 1 … ``steps`` of ``archive`` run in libcosim."""
    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(str(archive), step_size=round(step_s * NS))
    index = ex.slave_index_from_instance_name("Attitude")
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(index)}
    series = CosimObserver.create_time_series()
    ex.add_observer(series)
    for a in ANGLES:
        assert series.start_time_series(index, vr[a], CosimVariableType.REAL)
    assert ex.step(steps), "libcosim stopped with an error (see its log)"
    assert ex.status().current_time == round(steps * step_s * NS)
    out = []
    for a in ANGLES:   # from step 1: libcosimpy 0.0.6 drops a sample when starting at step 0
        _, numbers, values = series.time_series_real_samples(index, vr[a], from_step=1,
                                                             sample_count=steps)
        assert list(numbers) == list(range(1, steps + 1))
        out.append(values)
    return np.array(out)


def our_angles(run) -> np.ndarray:
    return np.array([run.records[f"Attitude.{a}"] for a in ANGLES])


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """fig19b shortened to 11 steps, exported through the command line."""
    out = tmp_path_factory.mktemp("export") / "fig19b.ssp"
    sets = [x for s in SHORT + JACOBI for x in ("--set", s)]
    assert main(["export-ssp", str(FIG19B), "-o", str(out), *sets]) == 0
    return out


def test_export_writes_an_ssp_1_0_archive(exported):
    with zipfile.ZipFile(exported) as archive:
        names = set(archive.namelist())
        root = ET.fromstring(archive.read(ssp.SSD_NAME))
    assert names == {ssp.SSD_NAME, *(f"resources/{n}.{kind}" for n in
                                     ("Structure", "Environment", "Attitude")
                                     for kind in ("fmu", "ssv"))}
    assert root.tag == f"{{{ssp.NS['ssd']}}}SystemStructureDescription"
    comps = root.findall("ssd:System/ssd:Elements/ssd:Component", ssp.NS)
    assert {c.get("name"): c.get("source") for c in comps} == {
        n: f"resources/{n}.fmu" for n in ("Environment", "Attitude", "Structure")}
    fixed = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                      "osp:FixedStepAlgorithm", ssp.NS)
    assert float(fixed.get("baseStepSize")) == 5.0, "the step [s] for libcosim"
    assert not list(exported.parent.glob("*.part")), "no temporary file left"


def test_exported_ssp_in_libcosim_matches_our_jacobi(exported):
    """libcosim's fixed-step Jacobi = our Jacobi (zoh) from the same t0 state, to 1e-9 rad."""
    prepared = load_archive(exported, JACOBI)
    s = prepared.settings
    master = LibcosimStart(prepared.system, algorithm_for(s.algorithm, list(prepared.system.slaves),
                                                          s.extrapolation),
                           s.step, 0.0, observers_for(prepared.system, s.fields_every))
    ours = our_angles(master.run(s.t_end))
    prepared.close()
    steps = ours.shape[1] - 1
    assert steps == 11
    theirs = libcosim_angles(exported, 5.0, steps)
    assert np.max(np.abs(ours)) > 1e-5, "the angles should have moved"
    diff = np.max(np.abs(theirs - ours[:, 1:]))
    assert diff < 1e-9, f"libcosim vs our Jacobi: {diff:.3e} rad"


def test_the_sun_system_runs_in_libcosim_as_in_our_jacobi(tmp_path):
    """The four FMUs of a sun scenario (the Thermal's δT to the Structure, the Sun to both,
    the radiation pressure on), exported and run by libcosim: its Jacobi equals ours from the
    same t0 procedure, to 1e-9 rad over 11 steps, as for the paper's three."""
    archive = tmp_path / "sun.ssp"
    sets = [x for s in SHORT + JACOBI for x in ("--set", s)]
    assert main(["export-ssp", str(REPO / "scenarios" / "sun" / "leo_pinned.toml"), "-o",
                 str(archive), *sets]) == 0
    prepared = load_archive(archive, JACOBI)
    assert sorted(prepared.system.slaves) == ["Attitude", "Environment", "Structure", "Thermal"]
    s = prepared.settings
    master = LibcosimStart(prepared.system, algorithm_for(s.algorithm, list(prepared.system.slaves),
                                                          s.extrapolation),
                           s.step, 0.0, observers_for(prepared.system, s.fields_every))
    run = master.run(s.t_end)
    prepared.close()
    ours = our_angles(run)
    assert np.max(np.abs(run.records["Structure.radiation_torque_y"])) > 50.0, "dawn: 82 N m"
    theirs = libcosim_angles(archive, 5.0, ours.shape[1] - 1)
    assert np.max(np.abs(ours)) > 1e-5, "the angles should have moved"
    diff = np.max(np.abs(theirs - ours[:, 1:]))
    assert diff < 1e-9, f"libcosim vs our Jacobi: {diff:.3e} rad"


def test_our_consistent_start_differs_from_libcosim_only_by_the_t0_defect(exported):
    """With our t0 iteration the angles differ by the unsettled t0 coupling torque of libcosim:
    ~8e-9 rad after 11 steps, < 1e-3 of the angles' size (6e-5 rad)."""
    with load_archive(exported, JACOBI) as plan:
        ours = our_angles(plan.simulate(progress=False))
    theirs = libcosim_angles(exported, 5.0, ours.shape[1] - 1)
    diff = np.max(np.abs(theirs - ours[:, 1:]))
    assert diff < 1e-3 * np.max(np.abs(ours)), f"{diff:.3e} rad"


HAND_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="handmade"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="ssps">
    <ssd:Elements>
      <ssd:Component name="Environment" source="resources/env.fmu">
        <ssd:Connectors>
          <ssd:Connector name="orbit_rate" kind="output"><ssc:Real unit="rad/s"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="env"><ssv:Parameters>{Environment}
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="Attitude" source="resources/att.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="att"><ssv:Parameters>{Attitude}
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="Structure" source="resources/str.fmu">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/structure.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>{connections}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="55">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="5"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""
HAND_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="structure"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>{Structure}
  </ssv:Parameters>
</ssv:ParameterSet>
"""
FMU_FILES = {"Environment": "env.fmu", "Attitude": "att.fmu", "Structure": "str.fmu"}


def _parameter_xml(values: dict) -> str:
    kind = {float: "Real", int: "Integer", str: "String"}
    return "".join(f'\n<ssv:Parameter name="{k}"><ssv:{kind[type(v)]} '
                   f'value="{repr(v) if isinstance(v, float) else v}"/></ssv:Parameter>'
                   for k, v in values.items())


def write_archive(path: Path, ssd: str, members: dict[str, bytes | Path] = ()) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("SystemStructure.ssd", ssd)
        for name, data in dict(members).items():
            if isinstance(data, Path):
                archive.write(data, name)
            else:
                archive.writestr(name, data)
    return path


def hand_archive(path: Path, scenario) -> Path:
    """The SSPS system of ``scenario`` written by hand: our FMUs renamed, one .ssv file."""
    from orchestrator.run.fmus import build_fmus
    from orchestrator.scenario.registry import DEFAULT_CONNECTIONS

    fmus = build_fmus(FMU_DIR)
    params = {n: _parameter_xml(v) for n, v in scenario.structure().parameters.items()}
    links = "".join(f'\n<ssd:Connection startElement="{c.source_slave}" startConnector='
                    f'"{c.source_variable}" endElement="{c.target_slave}" endConnector='
                    f'"{c.target_variable}"/>' for c in DEFAULT_CONNECTIONS)
    ssd = HAND_SSD.format(connections=links, **params)
    members = {f"resources/{f}": fmus[n] for n, f in FMU_FILES.items()}
    members["resources/structure.ssv"] = HAND_SSV.format(**params).encode()
    return write_archive(path, ssd, members)


def test_hand_written_ssp_runs_like_its_toml_scenario(tmp_path):
    """`ssps run` of the archive (no annotation: the default, the strong scheme, since the
    archive has the attitude–panel pair) = the TOML run, to 1e-12 rad."""
    scenario = load(FIG19B, SHORT)
    archive = hand_archive(tmp_path / "hand.ssp", scenario)
    out = tmp_path / "results"
    assert main(["run", str(archive), "--out", str(out)]) == 0
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    table = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    summary = json.loads((out / "summary.json").read_text())["simulate"]
    assert summary["algorithm"] == scenario.values["simulation.algorithm"] == "strong"
    assert summary["steps"] == 11 and summary["complete"]
    reference = simulated(scenario)
    np.testing.assert_allclose(table["time_s"], reference.times, rtol=0, atol=1e-12)
    for a in ANGLES:
        np.testing.assert_allclose(table[f"Attitude.{a}"], reference.records[f"Attitude.{a}"],
                                   rtol=0, atol=1e-12, err_msg=f"{a}: SSP run vs TOML run")
    assert summary["max_abs_rad"]["roll"] > 1e-5


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_any_algorithm_runs_an_archive_with_the_scenario_files_summary(exported, tmp_path,
                                                                       algorithm):
    """``--set simulation.algorithm=…`` on an archive resolves ``auto`` as a scenario does
    (it used to end in a traceback), and the run gives the summary keys of the same system
    run from its scenario file."""
    out = tmp_path / algorithm
    assert main(["run", str(exported), "--out", str(out), "--set",
                 f"simulation.algorithm={algorithm}", "--set",
                 "simulation.extrapolation=auto"]) == 0
    ours = json.loads((out / "summary.json").read_text())["simulate"]
    assert ours["algorithm"] == algorithm and ours["complete"] and ours["steps"] == 11
    toml = tmp_path / f"{algorithm}-toml"
    sets = [x for s in SHORT + [f"simulation.algorithm={algorithm}"] for x in ("--set", s)]
    assert main(["run", str(FIG19B), "--out", str(toml), *sets]) == 0
    theirs = json.loads((toml / "summary.json").read_text())["simulate"]
    assert ours.keys() == theirs.keys()
    assert ours["max_abs_rad"] == pytest.approx(theirs["max_abs_rad"], rel=1e-12, abs=0)


def _refused(archive: Path, tmp_path: Path, capsys, *words: str) -> None:
    out = tmp_path / "never"
    assert main(["run", str(archive), "--out", str(out)]) == 2
    message = capsys.readouterr().err
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"
    assert not out.exists(), "nothing may be written for bad input"


def test_malformed_ssd_is_refused(tmp_path, capsys):
    archive = write_archive(tmp_path / "bad.ssp", "<ssd:SystemStructureDescription><ssd:Sys")
    _refused(archive, tmp_path, capsys, "SystemStructure.ssd", "malformed XML")


def test_ssd_without_system_is_refused(tmp_path, capsys):
    ssd = ('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/'
           'SystemStructureDescription" version="1.0" name="x"/>')
    _refused(write_archive(tmp_path / "empty.ssp", ssd), tmp_path, capsys,
             "SystemStructure.ssd", "ssd:System")


def test_missing_fmu_in_archive_is_refused(tmp_path, capsys):
    scenario = load(FIG19B, SHORT)
    archive = hand_archive(tmp_path / "full.ssp", scenario)
    broken = tmp_path / "missing.ssp"
    with zipfile.ZipFile(archive) as src, zipfile.ZipFile(broken, "w") as dst:
        for item in src.infolist():
            if item.filename != "resources/att.fmu":
                dst.writestr(item, src.read(item))
    _refused(broken, tmp_path, capsys, "'Attitude'", "resources/att.fmu", "no such FMU")


@pytest.mark.parametrize("member", ["../escaped.txt", "resources/../../escaped.txt",
                                    "/tmp/ssps_absolute_member.txt"])
def test_member_escaping_the_extraction_folder_is_refused(tmp_path, capsys, member):
    inner = tmp_path / "inner"
    inner.mkdir()
    archive = write_archive(inner / "slip.ssp", HAND_SSD, {member: b"owned"})
    _refused(archive, tmp_path, capsys, repr(member), "refused")
    assert not (tmp_path / "escaped.txt").exists() and not (inner / "escaped.txt").exists()


def test_export_of_a_non_simulate_scenario_writes_nothing(tmp_path, capsys):
    out = tmp_path / "modes.ssp"
    toml = REPO / "scenarios" / "paper" / "fig05_modes_leo.toml"
    assert main(["export-ssp", str(toml), "-o", str(out)]) == 2
    assert "simulate" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
