"""The dynamics figures: each writes a PNG from synthetic data; the snapshot-time selection and
the Euler-angle axis rule are checked exactly."""
import numpy as np
import pytest

from orchestrator.results import figures_dynamics as fd

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
ANOMALY = np.linspace(0.0, 60.0, 601)          # 10 orbits, every 0.1 rad


def assert_png(path):
    data = path.read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 1000


def test_nearest_indices_on_a_uniform_record():
    chosen = fd.nearest_indices(ANOMALY, (0.0, 1.1, 2.2, 3.3, 4.4, 5.5, 6.7, 7.8, 8.9, 10.0))
    assert chosen.tolist() == [0, 11, 22, 33, 44, 55, 67, 78, 89, 100]


def test_nearest_indices_on_an_uneven_record():
    recorded = np.array([0.0, 1.0, 3.0, 7.0])
    assert fd.nearest_indices(recorded, [2.1, -5.0, 100.0, 0.4, 2.0]).tolist() == [2, 0, 3, 0, 1]


def test_symmetric_limit_keeps_the_limit_when_the_angles_fit():
    small = 0.004 * np.sin(ANOMALY)
    assert fd.symmetric_limit(0.01, small, -small, np.full(3, 0.01)) == 0.01


def test_symmetric_limit_grows_symmetrically_over_large_angles():
    assert fd.symmetric_limit(0.01, np.array([0.0, -0.03]), np.array([0.02])) == pytest.approx(
        fd.LIMIT_MARGIN * 0.03)
    assert fd.symmetric_limit(0.01, np.array([np.nan, 0.005, np.inf])) == 0.01


def test_euler_angles(tmp_path):
    path = tmp_path / "euler.png"
    fd.euler_angles(ANOMALY, 0.008 * np.sin(ANOMALY), 0.005 * np.cos(0.5 * ANOMALY),
                    0.02 * np.sin(0.1 * ANOMALY), path, "synthetic")
    assert_png(path)


def test_thermal_input(tmp_path):
    nu = np.linspace(0.0, 2 * np.pi, 200)
    path = tmp_path / "thermal.png"
    fd.thermal_input(nu, 4.5 * np.sin(nu) - 0.5 * (1 - np.cos(nu)), path, "synthetic")
    assert_png(path)


def test_panel_snapshots(tmp_path):
    x_nodes = np.linspace(-750.0, 750.0, 16)
    y_nodes = np.linspace(-700.0, 700.0, 15)
    x, y = np.meshgrid(x_nodes, y_nodes, indexing="ij")
    w = np.sin(ANOMALY)[:, None, None] * (x ** 2 + y ** 2)[None] / 1e4
    path = tmp_path / "snapshots.png"
    fd.panel_snapshots(ANOMALY, x_nodes, y_nodes, w, path, "synthetic")
    assert_png(path)
    with pytest.raises(ValueError, match="shape"):
        fd.panel_snapshots(ANOMALY, x_nodes, y_nodes, w.transpose(0, 2, 1), path, "synthetic")


def test_angle_sweep(tmp_path):
    amplitudes = np.linspace(0.1, 1.0, 10)
    path = tmp_path / "sweep.png"
    series = [(label, amplitudes, 0.004 * amplitudes, 0.002 * amplitudes,
               0.008 * amplitudes ** 2, np.round(200 * amplitudes).astype(int))
              for label in ("LEO", "GEO")]
    fd.angle_sweep(series, fd.AMPLITUDE_LABEL, path, "synthetic")
    assert_png(path)


def test_slack_history(tmp_path):
    path = tmp_path / "slack.png"
    slack = np.round(20 * (1 + np.sin(ANOMALY))).astype(int)
    fd.slack_history(ANOMALY, slack, 150.0 + 30.0 * np.cos(ANOMALY), path, "synthetic")
    assert_png(path)
