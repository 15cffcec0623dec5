"""A δT profile file is read when the scenario is checked, bounded, and its own problem is the
message (issue 15: an empty, one-row, non-monotone or NaN CSV ended in exit 1 with numpy's
"array of sample points is empty" and a timeseries.csv of only a header; /dev/zero was read
for 6 GB and crashed the host)."""
import os

import pytest

from components.environment.model import Environment
from components.environment.delta_T_profile import MAX_TABLE_BYTES, MAX_TABLE_ROWS
from orchestrator.cli import main

SIMULATE = """[scenario]
kind = "simulate"
[delta_T]
profile = "{profile}"
[simulation]
orbits = 0.01
"""


def _refused(tmp_path, capsys, profile, *words):
    path = tmp_path / "scenario.toml"
    path.write_text(SIMULATE.format(profile=profile), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    message = capsys.readouterr().err
    for word in ("delta_T.profile", *words):
        assert word in message, f"{word!r} not in {message!r}"
    assert "array of sample points" not in message
    assert not out.exists(), "bad input must write nothing"


@pytest.mark.parametrize("content, words", [
    (b"", ("needs at least two rows, has 0",)),
    (b"0,1\n", ("needs at least two rows, has 1",)),
    (b"0,1\n2,3\n1,2\n", ("row 3", "true anomaly 1.0 rad does not increase")),
    (b"0,1\n1,nan\n", ("row 2", "non-finite value '1,nan'")),
    (b"0,1\n\xff\xfe\x00\x01garbage", ("not UTF-8 text",)),
    (b"0,1\n1,2\x00\n", ("NUL byte",)),
    (b"nu,dT\n0,1\n1," + b"9" * 200_000 + b"\n", ("row 3", "not a CSV row")),
])
def test_a_bad_profile_file_is_bad_input_with_its_own_problem(tmp_path, capsys, content,
                                                              words):
    (tmp_path / "profile.csv").write_bytes(content)
    _refused(tmp_path, capsys, tmp_path / "profile.csv", *words)


def test_a_device_or_a_fifo_is_not_read(tmp_path, capsys):
    """/dev/zero never ends; a FIFO without a writer would block the open."""
    _refused(tmp_path, capsys, "/dev/zero", "not a regular file")
    os.mkfifo(tmp_path / "fifo.csv")
    _refused(tmp_path, capsys, tmp_path / "fifo.csv", "not a regular file")


def test_a_profile_beyond_its_size_or_rows_is_refused(tmp_path, capsys):
    (tmp_path / "big.csv").write_bytes(b"#" * (MAX_TABLE_BYTES + 1))
    _refused(tmp_path, capsys, tmp_path / "big.csv", f"larger than {MAX_TABLE_BYTES:,} bytes")
    rows = "".join(f"{k * 1e-5!r},0\n" for k in range(MAX_TABLE_ROWS + 2))
    (tmp_path / "rows.csv").write_text(rows)
    _refused(tmp_path, capsys, tmp_path / "rows.csv", f"more than {MAX_TABLE_ROWS:,} rows")


def test_a_table_at_its_row_cap_is_read(tmp_path):
    """The cap is not below what it admits: MAX_TABLE_ROWS rows and a header."""
    step = 6.0 / MAX_TABLE_ROWS
    rows = "nu,dT\n" + "".join(f"{k * step!r},1\n" for k in range(MAX_TABLE_ROWS))
    (tmp_path / "rows.csv").write_text(rows)
    env = Environment(thermal_profile=str(tmp_path / "rows.csv"))
    env.initialize(0.0)
    assert env.outputs()["temperature_difference"] == 1.0


def test_the_component_reads_a_profile_bounded_as_well():
    """An FMU's Environment gets the path as a parameter (an SSP archive, a foreign host): the
    component refuses /dev/zero itself, with a ValueError an FMU turns into fmi2Error."""
    with pytest.raises(ValueError, match="'/dev/zero': not a regular file"):
        Environment(thermal_profile="/dev/zero")
