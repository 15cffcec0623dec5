"""Temperature-difference profiles over the orbit (components/environment/delta_T_profile.py)."""
import math

import numpy as np
import pytest

from components.environment.delta_T_profile import TableProfile, thermal_profile

# 1e5 samples per period: the sampled extremum of a 4.5 K harmonic is off by at most
# 4.5 * (2 pi / 1e5)^2 / 8 ~ 2e-9 K, far below the 0.01 K tolerance
DENSE = np.linspace(0.0, 2.0 * math.pi, 100_001)


def test_paper_profile_is_zero_at_perigee_reference():
    assert thermal_profile("paper")(0.0) == 0.0, "paper profile must start at 0 K at nu = 0"


def test_paper_profile_extremes():
    """4.5 sin ν − 0.5 (1 − cos ν) peaks at ±√(4.5² + 0.5²) − 0.5 = +4.028 / −5.028 K."""
    values = thermal_profile("paper")(DENSE)
    peak = math.hypot(4.5, 0.5)
    # 1e-6 K: the sampling error is ~1e-9 K (see DENSE)
    assert abs(values.max() - (peak - 0.5)) < 1e-6, f"max delta_T = {values.max()} K"
    assert abs(values.min() + (peak + 0.5)) < 1e-6, f"min delta_T = {values.min()} K"


def test_amplitude_scales_the_profile():
    base = thermal_profile("paper")(DENSE)
    scaled = thermal_profile("paper", amplitude=0.3)(DENSE)
    # one extra multiplication per value: a rounding error of a few ulps
    assert np.allclose(scaled, 0.3 * base, rtol=1e-15, atol=1e-15), "A scales delta_T linearly"


def test_constant_profile():
    values = thermal_profile("constant", amplitude=2.0, delta_T=-0.1)(DENSE)
    assert np.all(values == -0.2), "constant profile is amplitude * delta_T everywhere"


def _write(tmp_path, text, name="profile.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_table_interpolates_linearly_and_wraps_periodically(tmp_path):
    half_pi = math.pi / 2
    path = _write(tmp_path, "true_anomaly_rad,delta_T_K\n"
                  f"0,1\n{half_pi},3\n{math.pi},-1\n{3 * half_pi},0\n")
    profile = thermal_profile("table", table=path)
    # piecewise-linear between rows; exact to rounding of the anomaly arithmetic (1e-12 K)
    checks = {0.5 * half_pi: 2.0, 1.5 * half_pi: 1.0,
              3.5 * half_pi: 0.5,                      # last row -> first row at 2 pi
              3.5 * half_pi + 6 * math.pi: 0.5,        # three orbits later
              -0.5 * half_pi: 0.5}                     # before the first row
    for nu, expected in checks.items():
        assert abs(profile(nu) - expected) < 1e-12, f"delta_T({nu}) = {profile(nu)}, not {expected}"


def test_table_may_close_the_period_with_the_first_row(tmp_path):
    path = _write(tmp_path, f"0,2\n{math.pi},-2\n{2 * math.pi},2\n")
    profile = TableProfile.from_csv(path, amplitude=0.5)
    assert abs(profile(1.5 * math.pi) - 0.0) < 1e-12, "closing row at 2 pi is the first row"


@pytest.mark.parametrize("text, reason", [
    ("0,1\n1,2\n1,3\n", "does not increase"),
    ("0,1\n2,nan\n", "non-finite"),
    ("0,1\n1,2,3\n", "expected two numbers"),
    ("0,0\n180,1\n360,0\n", "more than one period"),
    ("0,1\n", "at least two rows"),
    (f"0,1\n{2 * math.pi},2\n", "differs from the first"),
])
def test_bad_tables_are_rejected_naming_the_file(tmp_path, text, reason):
    path = _write(tmp_path, text, name="bad_table.csv")
    with pytest.raises(ValueError, match=reason) as err:
        thermal_profile("table", table=path)
    assert "bad_table.csv" in str(err.value), f"message must name the file: {err.value}"


def test_missing_table_is_rejected_naming_the_file(tmp_path):
    with pytest.raises(ValueError, match="no_such_profile.csv"):
        thermal_profile("table", table=tmp_path / "no_such_profile.csv")
