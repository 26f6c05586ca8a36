"""Figures and the HTML report of a comparison (issue 5 §1)."""
import re

from drillrig.comparison import compare
from drillrig.processing.results import Spectrum

from compare_synth import realisation, spectrum


def two_signal(x, y, run_id):
    a, b = spectrum(x, run_id), spectrum(y, run_id, signal_name="sf_accel_z")
    return Spectrum(a.frequency_hz, {**a.psd, **b.psd}, {**a.units, **b.units}, a.resolution_hz, a.overlap,
                    a.window, a.n_segments, run_id)


def test_report_has_index_html_referencing_every_png_it_wrote(tmp_path, rng):
    meas = two_signal(realisation(rng, extra_tone_hz=4.75, tone_amplitude=0.6), realisation(rng), "meas")
    c = compare(meas, [two_signal(realisation(rng), 2 * realisation(rng), f"sim{i}") for i in range(3)])
    index = c.write_report(tmp_path / "rep")
    assert index == tmp_path / "rep" / "index.html" and index.exists()
    page = index.read_text(encoding="utf-8")
    pngs = sorted(p.name for p in (tmp_path / "rep").glob("*.png"))
    assert len(pngs) == len(c.signals) + 1  # one overlay per signal and the heat map
    referenced = set(re.findall(r'src="([^"]+\.png)"', page))
    assert referenced == set(pngs)
    for name in pngs:
        assert (tmp_path / "rep" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for finding in c.findings:  # the words are on the page (html-escaped text has no specials here)
        assert finding in page
    assert (tmp_path / "rep" / "comparison.json").exists()


def test_write_figures_returns_the_pngs(tmp_path, rng):
    m = spectrum(realisation(rng), "meas")
    paths = compare(m, [m]).write_figures(tmp_path)
    assert sorted(p.name for p in paths) == ["band_errors.png", "psd_ru_accel_z.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
