"""timeseries.csv's rows: the fast writer (the repr of each row's list) gives the bytes that
csv.writer gave with repr() of each value — the file's format is public (docs/results.md) and a
run's table is compared byte for byte before and after a change — and reads back to the same
doubles."""
import csv
import io

import numpy as np

from orchestrator.results.simulation_files import csv_rows

AWKWARD = [0.0, -0.0, 1.0, -1.5, 0.1, 1e-5, 1e16, 1.2345678901234567e-300, 5e-324,
           1.7976931348623157e308, np.nan, np.inf, -np.inf, 2.0 ** 53 + 2, 3.0, 123456789.0]


def _as_before(table: np.ndarray) -> str:
    out = io.StringIO(newline="")
    csv.writer(out).writerows([repr(float(x)) for x in row] for row in table)
    return out.getvalue()


def test_the_rows_are_the_bytes_csv_writer_gave():
    rng = np.random.default_rng(7)
    table = np.column_stack([np.array(AWKWARD), rng.normal(size=len(AWKWARD)) * 1e3,
                             rng.integers(-9, 9, len(AWKWARD)).astype(float)])
    assert csv_rows(table) == _as_before(table)


def test_one_column_and_no_rows():
    assert csv_rows(np.array([[0.5], [5.0]])) == "0.5\r\n5.0\r\n"
    assert csv_rows(np.empty((0, 4))) == ""


def test_the_text_reads_back_to_the_same_doubles():
    table = np.random.default_rng(3).normal(size=(50, 6)) * 10.0 ** np.arange(-150, 150, 50)
    read = np.array([[float(x) for x in row] for row in csv.reader(io.StringIO(csv_rows(table)))])
    assert np.array_equal(read, table)
