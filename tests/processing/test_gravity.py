"""Gravity correction (Appendix B) against IMU signals synthesised from a known trajectory.

The synthesis here is independent of the code under test: orientation and position are smooth
functions of time, body rates come from finite differences of the scipy Rotation, and the
accelerometers read specific force f = R^T (a - g_vec), g_vec = (0, 0, -g).
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from drillrig.processing import gravity

G = 9.81
FS = 100.0          # processing runs gravity correction after decimation to 100 Hz
T_STILL = 5.0       # stationary period at the start
DEG = np.pi / 180


def _ramp(t):
    """0 while stationary, smooth 2 s ramp to 1."""
    x = np.clip((t - T_STILL) / 2.0, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def _orientation(t):
    w = _ramp(t)
    roll = 2 * DEG + w * 8 * DEG * np.sin(2 * np.pi * 0.4 * t)            # within +/-10 deg
    pitch = -3 * DEG + w * 7 * DEG * np.sin(2 * np.pi * 0.25 * t + 0.5)   # within +/-10 deg
    yaw = w * 5 * DEG * np.sin(2 * np.pi * 0.1 * t)
    return Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))


def _position(t):
    w = _ramp(t)
    return np.vstack([2.0 * t * w + w * 0.05 * np.sin(2 * np.pi * 0.5 * t),
                      w * 0.02 * np.sin(2 * np.pi * 0.7 * t),
                      w * 0.01 * np.sin(2 * np.pi * 3.5 * t)])   # boom bounce, ~4.8 m/s^2 peak


def _synthesise(duration_s=40.0, bias=(0.0, 0.0, 0.0), gyro_noise=0.0, accel_noise=0.0, seed=0):
    t = np.arange(int(duration_s * FS)) / FS
    h = 1e-3
    acc = (_position(t + h) - 2 * _position(t) + _position(t - h)) / h**2          # earth frame
    hr = 1e-5
    omega = (_orientation(t - hr).inv() * _orientation(t + hr)).as_rotvec().T / (2 * hr)  # body rates
    rot = _orientation(t)
    f = rot.inv().apply((acc - np.array([[0.0], [0.0], [-G]])).T).T
    rng = np.random.default_rng(seed)
    gyro = omega + np.reshape(bias, (3, 1)) + gyro_noise * rng.standard_normal(omega.shape)
    f = f + accel_noise * rng.standard_normal(f.shape)
    return t, f, gyro, acc, rot


def _correct(f, gyro):
    still = slice(0, int(T_STILL * FS))
    roll0, pitch0 = gravity.stationary_attitude(f[:, still])
    bias = gravity.gyro_bias(gyro[:, still])
    rot = gravity.propagate_orientation(gyro, FS, roll0, pitch0, bias)
    return gravity.boom_linear_acceleration(f, rot), rot


def _rms(x):
    return np.sqrt(np.mean(x**2, axis=-1))


def test_stationary_attitude_recovers_roll_and_pitch_of_a_still_sensor():
    for roll, pitch in [(0.0, 0.0), (5 * DEG, -8 * DEG), (-10 * DEG, 10 * DEG), (30 * DEG, 40 * DEG)]:
        f = Rotation.from_euler("ZYX", [0.3, pitch, roll]).inv().apply([0.0, 0.0, G])  # yaw is unobservable
        got = gravity.stationary_attitude(np.repeat(f[:, None], 50, axis=1))
        assert got == pytest.approx((roll, pitch), abs=1e-12)


def test_gyro_bias_is_the_stationary_mean():
    rng = np.random.default_rng(1)
    gyro = np.array([[0.01], [-0.02], [0.005]]) + 1e-3 * rng.standard_normal((3, 1000))
    np.testing.assert_allclose(gravity.gyro_bias(gyro), [0.01, -0.02, 0.005], atol=1e-4)


def test_constant_yaw_rate_turns_about_earth_vertical():
    n, rate = 501, 0.2   # rad/s for 5 s -> 1 rad
    gyro = np.tile([[0.0], [0.0], [rate]], n)
    rot = gravity.propagate_orientation(gyro, FS, 0.0, 0.0, np.zeros(3))
    expected = Rotation.from_rotvec(np.outer(np.arange(n) / FS * rate, [0, 0, 1]))
    assert np.max((rot.inv() * expected).magnitude()) < 1e-12


def test_noiseless_trajectory_is_recovered_to_integration_accuracy():
    t, f, gyro, acc, rot_true = _synthesise()
    lin, rot = _correct(f, gyro)
    assert np.max((rot.inv() * rot_true).magnitude()) < 5e-5  # rad, trapezoidal rule at 100 Hz (1e-5 seen)
    assert np.max(np.abs(lin - acc)) < 1e-3                    # m/s^2 (2e-4 seen)


def test_biased_noisy_gyro_matches_truth_and_beats_constant_g_subtraction():
    # IMU300CC-like errors: 0.5-1 deg/s bias, 0.2 deg/s noise per 100 Hz sample, 0.02 m/s^2 accel noise
    t, f, gyro, acc, _ = _synthesise(bias=(0.01, -0.015, 0.008), gyro_noise=0.003, accel_noise=0.02)
    lin, _ = _correct(f, gyro)
    moving = t > T_STILL
    err = _rms((lin - acc)[:, moving])
    naive = _rms((f - np.array([[0.0], [0.0], [G]]) - acc)[:, moving])   # constant-g subtraction
    assert np.all(err < [0.06, 0.06, 0.03]), err     # m/s^2 over 35 s of motion (0.02-0.033 seen)
    assert np.all(err[:2] < 0.1 * naive[:2]), (err, naive)   # horizontal: g sin(tilt) removed
    assert err[2] < 0.1 * naive[2], (err, naive)     # vertical: g (1 - cos(tilt)) removed


def _rot_y(theta):
    c, s = np.cos(theta), np.sin(theta)
    m = np.zeros((len(theta), 3, 3))
    m[:, 0, 0] = m[:, 2, 2] = c
    m[:, 0, 2], m[:, 2, 0], m[:, 1, 1] = s, -s, 1.0
    return m


def test_subframe_and_row_unit_single_axis_sensors():
    t, f, gyro, acc, rot_true = _synthesise(bias=(0.01, -0.015, 0.008), gyro_noise=0.003, accel_noise=0.02)
    theta_sf = 4 * DEG * np.sin(2 * np.pi * 4.0 * t) * _ramp(t) - 1 * DEG   # subframe bounce about the hinge
    # subframe attitude by hand: boom matrix times the hinge pitch about the boom's y axis (B.10)
    r_sf = rot_true.as_matrix() @ _rot_y(theta_sf)
    a_sf = acc + np.vstack([0 * t, 0 * t, 0.5 * np.sin(2 * np.pi * 4.0 * t)])   # extra vertical motion
    sensor_axis = r_sf[:, :, 2]                                                  # subframe z in earth
    s = np.einsum("ni,in->n", sensor_axis, a_sf + np.array([[0.0], [0.0], [G]]))  # u . R^T (a - g_vec)
    truth = np.einsum("ni,in->n", sensor_axis, a_sf)

    exact = gravity.axis_linear_acceleration(s, gravity.subframe_rotation(rot_true, theta_sf))
    np.testing.assert_allclose(exact, truth, atol=1e-9)

    _, rot = _correct(f, gyro)   # as in processing: boom attitude from the gyro
    got = gravity.axis_linear_acceleration(s, gravity.subframe_rotation(rot, theta_sf))
    moving = t > T_STILL
    err, naive = _rms((got - truth)[moving]), _rms((s - G - truth)[moving])
    assert err < 0.01 and err < 0.2 * naive, (err, naive)


def test_subframe_axis_with_the_boom_rotation_is_the_subframe_rotation_of_the_axis():
    """What processing uses instead of composing the rotations: the same acceleration along the axis."""
    t, f, gyro, acc, rot_true = _synthesise(bias=(0.01, -0.015, 0.008), gyro_noise=0.003, accel_noise=0.02)
    theta_sf = 4 * DEG * np.sin(2 * np.pi * 4.0 * t) * _ramp(t) - 1 * DEG
    s = 9.81 + np.sin(2 * np.pi * 3.0 * t)
    for axis in ((0.0, 0.0, 1.0), (0.3, -0.2, 2.0)):
        expected = gravity.axis_linear_acceleration(s, gravity.subframe_rotation(rot_true, theta_sf), axis=axis)
        got = gravity.axis_linear_acceleration(s, rot_true, axis=gravity.subframe_axis(theta_sf, axis))
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
