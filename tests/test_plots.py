"""What the figures show: checked on the matplotlib figures as they are saved."""

import numpy as np
import pytest

from phantom_cosim.app import plots, sweep_plots
from phantom_cosim.model import CONTINUOUS_TORQUE, JointLimits


@pytest.fixture
def saved(monkeypatch):
    """Figure file name -> the figure, as the writers hand them to save_figure."""
    figures = {}

    def keep(figure, path, dpi):
        figures[path.name] = figure
        return path
    monkeypatch.setattr(plots, "save_figure", keep)
    monkeypatch.setattr(sweep_plots, "save_figure", keep)
    return figures


def test_each_run_figure_has_at_most_one_legend_and_the_desired_path_shows_above_the_actual(default_run, tmp_path,
                                                                                            saved):
    plots.write_plots(default_run, tmp_path)
    for name in ("force.png", "tip_position.png", "joint_angles.png", "joint_torques.png", "tracking_error.png"):
        figure = saved[name]
        assert not [ax for ax in figure.axes if ax.get_legend() is not None], name  # no legend per panel
        assert len(figure.legends) == (1 if name == "tip_position.png" else 0), name
        assert "dashed: trajectory end" in figure._suptitle.get_text()
        assert figure.axes[1].get_ylabel().endswith(", up") == (name not in ("joint_angles.png", "joint_torques.png"))
    tip = saved["tip_position.png"]
    assert [t.get_text() for t in tip.legends[0].get_texts()] == ["desired", "actual"]
    for ax in tip.axes:
        actual, desired = (next(line for line in ax.get_lines() if line.get_label() == label)
                           for label in ("actual", "desired"))
        assert desired.get_zorder() > actual.get_zorder() and desired.get_linewidth() < actual.get_linewidth()


def _limit_lines(ax) -> list[float]:
    """The y values of the panel's horizontal red dashed lines."""
    return sorted(line.get_ydata()[0] for line in ax.get_lines()
                  if line.get_color() == "tab:red" and line.get_linestyle() == "--")


def test_the_joint_figures_draw_the_published_limits_beside_the_signals(default_run, tmp_path, saved):
    plots.write_plots(default_run, tmp_path)
    limits = JointLimits()  # the plant's defaults: the PHANToM 1.5's ranges and continuous torques
    for i, ax in enumerate(saved["joint_angles.png"].axes):
        assert _limit_lines(ax) == pytest.approx([limits.q_min[i], limits.q_max[i]])
        assert "range" in saved["joint_angles.png"]._suptitle.get_text()
    torques = saved["joint_torques.png"]
    assert "actuator limits" in torques._suptitle.get_text()
    for i, ax in enumerate(torques.axes):
        assert _limit_lines(ax) == pytest.approx([-CONTINUOUS_TORQUE[i], CONTINUOUS_TORQUE[i]])
        curve = next(line for line in ax.get_lines() if line.get_label() == f"tau{i + 1}")
        assert np.array_equal(curve.get_ydata(), default_run[f"controller.tau[{i + 1}]"])


def test_the_arm_figure_shows_the_tip_paths_at_their_own_scale_beside_the_arm(default_run, tmp_path, saved):
    plots.write_plots(default_run, tmp_path)
    arm, paths = saved["arm.png"].axes[:2]
    tip = np.array([default_run[f"plant.p[{i}]"] for i in (1, 2, 3)]) * 1e3  # mm
    width = [np.ptp(axis) for axis in tip]
    # the arm's panel spans the links (the shoulder lies some 200 mm from the path); the paths' spans them alone
    assert np.ptp(arm.get_ylim()) > 150.0
    for (low, high), extent in zip((paths.get_xlim(), paths.get_ylim(), paths.get_zlim()),
                                   (width[0], width[2], width[1])):
        assert extent <= high - low <= extent + 10.0 + 1e-6
    assert {line.get_label() for line in paths.get_lines()} == {"desired tip path", "actual tip path"}


def test_the_arm_figure_draws_no_pose_hidden_under_another(default_run, tmp_path, saved):
    plots.write_plots(default_run, tmp_path)
    ax = saved["arm.png"].axes[0]
    poses = [line for line in ax.get_lines() if line.get_label().startswith("t = ")]
    assert 2 <= len(poses) <= 6
    points = [np.array(line.get_data_3d()) for line in poses]
    for i in range(len(points)):
        for j in range(i):
            assert np.abs(points[i] - points[j]).max() > 3.0  # mm: any two differ somewhere
    # The arm rests from the trajectory's end (2 s) to the run's end (3 s): one pose stands for it.
    assert sum(float(line.get_label()[4:-2]) >= 2.0 for line in poses) <= 1


def test_the_check_figure_draws_the_reference_over_the_candidate_and_the_torque_limits(native_fmus, native_ssp,
                                                                                         tmp_path, monkeypatch):
    from phantom_cosim import outputs
    from phantom_cosim.app.check import run_checks, write_check_report

    figures = {}

    def keep(figure, path, dpi):
        figures[path.name] = figure
        return path
    monkeypatch.setattr(outputs, "save_figure", keep)
    checks, loops = run_checks(native_fmus["controller"], "controller", native_ssp)
    write_check_report(checks, loops, native_fmus["controller"], "controller", tmp_path)
    figure = figures["check.png"]
    for error_ax, torque_ax in np.reshape(figure.axes, (-1, 2)):
        for ax in (error_ax, torque_ax):
            reference = [line for line in ax.get_lines()
                         if line.get_linestyle() == "--" and line.get_color() == "black"]
            candidate = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
            assert reference and candidate
            # the reference thin on top of the wider candidate: both show where they coincide
            assert min(r.get_zorder() for r in reference) > max(c.get_zorder() for c in candidate)
            assert max(r.get_linewidth() for r in reference) < min(c.get_linewidth() for c in candidate)
        limits = sorted({sign * t for t in CONTINUOUS_TORQUE for sign in (-1, 1)})  # joints 2 and 3 share one
        assert _limit_lines(torque_ax) == pytest.approx(limits)


def _row(kp, kd, error):
    return {"status": "ok", "controller.Kp[1]": kp, "controller.Kd[1]": kd, "completion_time_s": 2.0,
            **{f"error_mean_abs_{a}_m": error for a in "xyz"}, **{f"tau_peak_{j}_Nm": 0.1 for j in (1, 2, 3)}}


def test_a_two_parameter_sweep_plot_tells_the_other_parameters_values_apart(tmp_path, saved):
    rows = [_row(kp, kd, 1e-3 * kp / kd) for kp in (500, 700, 900) for kd in (5, 10)]
    sweep_plots.write_sweep_plots(rows, ["controller.Kp[1]", "controller.Kd[1]"], tmp_path)
    figure = saved[sweep_plots.sweep_plot_name("controller.Kp[1]")]
    # the markers' legend is the figure's, for every panel; each panel's own tells the colours apart
    assert [t.get_text() for t in figure.legends[0].get_texts()] == ["controller.Kd[1] = 5", "controller.Kd[1] = 10"]
    assert figure.axes[1].get_legend() is None
    # completion (2.0 s) and the peak torques (0.1 N.m) are the same in every row: those panels say so
    notes = [[t.get_text() for t in ax.texts] for ax in figure.axes]
    assert notes == [[], ["the same in all 6 runs: 2 s"], ["the same in all 6 runs: 0.1 N.m"]]
    first_color = figure.axes[0].get_lines()[0].get_color()
    x_error = [line for line in figure.axes[0].get_lines() if line.get_color() == first_color]
    # one line per Kd, each through its own three points: error = Kp / Kd mm
    assert sorted(tuple(np.round(line.get_ydata(), 9)) for line in x_error) == [(50.0, 70.0, 90.0),
                                                                                 (100.0, 140.0, 180.0)]
