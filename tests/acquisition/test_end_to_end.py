"""Simulated cDAQ over a real gRPC connection, the real nidaqmx client, the recorder, the run file, processing."""
from __future__ import annotations

import numpy as np
from scipy import signal

from drillrig.acquisition.backend import DaqmxBackend
from drillrig.acquisition.recorder import Recorder
from drillrig.runfile import Spectrum, open_run

from acqhelpers import META, TEST_TONE, expected_raw, resting_signals


def _tone_power_db(f_hz, psd, f0_hz, half_band_hz=1.0):
    """10 log10 of the PSD integrated over f0 ± half_band (a sinusoid of amplitude A integrates to A²/2)."""
    band = np.abs(f_hz - f0_hz) <= half_band_hz
    return 10 * np.log10(np.trapezoid(psd[band], f_hz[band]))


def test_ten_seconds_end_to_end_tone_survives_acquisition_and_processing(hw, cals, start_sim, tmp_path):
    signals = resting_signals(hw, cals)
    sim = start_sim(hw, signals)
    path = tmp_path / "run.h5"
    res = Recorder(hw, cals, DaqmxBackend(hw, sim.address), path, META, duration_s=10.0).run()
    assert res.stopped_by == "duration" and res.error is None

    run = open_run(path)
    assert run.source == "acquired"
    assert run.daq_config_text == hw.daq.text
    n = int(10.0 * hw.sample_rate_hz)
    for ch in hw.channels:                       # sample counts exact for the duration
        st = run.raw_stats(ch.name)
        assert st.n_samples == n
        assert st.units == {"voltage": "V", "current": "A", "bridge": "V/V"}[ch.measurement]
        assert st.physical_channel == ch.physical_channel
    # what went through gRPC is exactly the scenario, quantised: nothing lost, duplicated or reordered
    want = expected_raw(hw, signals, n)
    for i, ch in enumerate(hw.channels):
        np.testing.assert_array_equal(run.raw(ch.name).data, want[i], err_msg=ch.name)

    name, f0, amp = TEST_TONE
    expected_db = 10 * np.log10(amp ** 2 / 2)
    # independent check: calibrate the raw tone channel and take scipy's Welch PSD (0.25 Hz, 50 % overlap)
    ch = hw.daq.channel(name)
    eng = cals[ch.sensor].apply(run.raw(name).data)
    fs = hw.sample_rate_hz
    f, p = signal.welch(eng, fs=fs, window="hann", nperseg=int(fs / 0.25), noverlap=int(fs / 0.5),
                        detrend="constant")
    assert abs(f[np.argmax(p[f > 0.5]) + np.count_nonzero(f <= 0.5)] - f0) <= 0.25
    assert abs(_tone_power_db(f, p, f0) - expected_db) <= 0.5

    # the real processing chain: calibration, decimation to 100 Hz, gravity correction, Welch PSD
    from drillrig.processing import process_run

    process_run(path, window_s=(1.0, 9.0), stationary_s=(0.0, 1.0))
    spectrum = Spectrum.from_run(open_run(path))
    f, p = spectrum.frequency_hz, spectrum.psd[ch.signal]
    assert spectrum.resolution_hz == 0.25
    assert abs(f[np.argmax(p)] - f0) <= 0.25
    assert abs(_tone_power_db(f, p, f0) - expected_db) <= 0.5
