"""Bad input to the micro diagnosis's readers and configuration, the PSD continuation against its closed form, and the
sub-resolution ratio at shifted master curves against the continued estimate itself."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from roadtex.diagnosis.micro_records import _frame_temperatures, fine_extension, fine_nodes, shift_nodes
from roadtex.errors import InputError
from roadtex.friction.psd_extension import PsdExtension, surface_tail
from roadtex.site.instruments.micro_campaign import effect_values


def test_effect_values_convert_units_and_name_bad_entries():
    out = effect_values([{"name": "rubber_warmup", "deficit_K": 8, "length_mm": 40}, {"name": "adhesion", "mu": 0.2}])
    assert out == {"warmup_deficit_K": 8.0, "warmup_length_m": pytest.approx(0.04), "adhesion_mu": 0.2}
    for bad, message in (([{"name": "glue"}], r"effects\[0\]: unknown effect 'glue'"),
                         ([{"name": "adhesion"}], r"effects\[0\] \(adhesion\): parameter 'mu' is required"),
                         ([{"name": "adhesion", "mu": 0.1, "tau": 1}], "unknown parameter 'tau'"),
                         ([{"name": "adhesion", "mu": "lots"}], "mu must be a number"),
                         ([{"name": "rubber_tg", "tg_C": -30}, {"name": "rubber_tg", "tg_C": -20}], "listed twice"),
                         ({"name": "adhesion"}, "must be a list")):
        with pytest.raises(ValueError, match=message):
            effect_values(bad)


def test_missing_frame_temperatures_name_the_file_and_field():
    t = pd.DataFrame({"run": ["a", "b"], "T_before_C": [20.0, np.nan], "T_after_C": [22.0, 23.0]})
    assert _frame_temperatures(t, ["a"], "temps.csv") == (20.0, 22.0)
    with pytest.raises(InputError, match="temps.csv.*T_before_C"):
        _frame_temperatures(t, ["b"], "temps.csv")
    with pytest.raises(InputError, match="T_after_C"):
        _frame_temperatures(t.drop(columns="T_after_C"), ["a"], "temps.csv")


def test_table_nodes_refuse_bad_ranges():
    np.testing.assert_allclose(shift_nodes({"shift_range_decades": [-0.5, 0.5], "shift_step_decades": 0.25}),
                               [-0.5, -0.25, 0.0, 0.25, 0.5])
    with pytest.raises(ValueError, match="must bracket 0"):
        shift_nodes({"shift_range_decades": [0.5, 1.0], "shift_step_decades": 0.25})
    with pytest.raises(ValueError, match="increasing positive"):
        fine_nodes({"fine_texture": {"lambda_min_range_mm": [0.2, 0.01], "n_grid": 5}})


def test_continuation_of_a_self_affine_spectrum_is_exact():
    """On an exact power law C ~ q^(-2(1+H)) the fitted H is H and the continuation is the same law."""
    H = 0.7
    q = np.geomspace(1e2, 2 * math.pi / 0.4e-3, 60)
    C = 1e-12 * (q / q[0]) ** (-2 * (1 + H))
    ext = PsdExtension(lambda_min_m=0.02e-3, from_wavelength_m=0.48e-3)
    assert ext.hurst(q, C) == pytest.approx(H, abs=1e-9)
    q2, C2, H2 = ext.extend(q, C)
    assert q2[-1] == pytest.approx(2 * math.pi / 0.02e-3) and np.all(np.diff(q2) > 0)
    np.testing.assert_allclose(C2, 1e-12 * (q2 / q[0]) ** (-2 * (1 + H)), rtol=1e-9)
    # A shortest wavelength above the trusted one only cuts the spectrum.
    q3, _, _ = PsdExtension(lambda_min_m=1e-3, from_wavelength_m=0.48e-3).extend(q, C)
    assert q3[-1] <= 2 * math.pi / 1e-3
    for bad in (dict(lambda_min_m=0.0, from_wavelength_m=1e-3), dict(lambda_min_m=1e-5, from_wavelength_m=True),
                dict(lambda_min_m=1e-5, from_wavelength_m=1e-3, hurst_bounds=(0.8, 0.2))):
        with pytest.raises(ValueError, match="PSD extension"):
            PsdExtension(**bad)


def test_surface_tail_is_the_median_windows_law_and_one_continuation_for_all():
    """Windows of one self-affine surface with scattered levels, and one over a joint (100 times the power):
    the surface's tail is the median window's law, and beyond the trusted end every window gets the same
    continuation, whatever its own tail."""
    H = 0.7
    q = np.geomspace(1e2, 2 * math.pi / 0.24e-3, 80)
    law = (q / q[0]) ** (-2 * (1 + H))
    levels = np.array([0.5, 0.8, 1.0, 1.25, 2.0, 100.0]) * 1e-12
    C = levels[:, None] * law
    C[2, 5] = 0.0  # an empty ring is no node, not a zero
    probe = PsdExtension(lambda_min_m=0.02e-3, from_wavelength_m=0.48e-3)
    C_end, H_fit = surface_tail(q, C, probe)
    q_end = 2 * math.pi / 0.48e-3
    median_level = np.exp(np.median(np.log(levels)))  # the median of log C: an even count takes the geometric mean
    assert H_fit == pytest.approx(H, abs=1e-9)
    assert C_end == pytest.approx(median_level * (q_end / q[0]) ** (-2 * (1 + H)), rel=1e-9)
    ext = PsdExtension.for_surface(0.02e-3, 0.48e-3, q, C)
    assert ext.tail == pytest.approx((C_end, H_fit))
    tails = []
    for row in C:
        q2, C2, H2 = ext.extend(q, row)
        beyond = q2 > q_end
        assert H2 == pytest.approx(H) and q2[-1] == pytest.approx(2 * math.pi / 0.02e-3)
        np.testing.assert_array_equal(C2[~beyond], row[q <= q_end])  # the window's own nodes up to the end
        tails.append(C2[beyond])
    np.testing.assert_allclose(np.vstack(tails), np.broadcast_to(tails[0], (len(C), tails[0].size)), rtol=0)
    np.testing.assert_allclose(tails[0], median_level * (q2[beyond] / q[0]) ** (-2 * (1 + H)), rtol=1e-9)
    # Per window (no tail) the joint window's continuation is its own, 100 times the median's.
    own = PsdExtension(0.02e-3, 0.48e-3).extend(q, C[-1])[1]
    assert own[-1] == pytest.approx(100e-12 / median_level * tails[0][-1], rel=1e-9)


def test_surface_tail_rejects_what_it_cannot_use():
    q = np.geomspace(1e2, 2 * math.pi / 0.24e-3, 40)
    C = np.vstack([1e-12 * (q / q[0]) ** -3.4] * 3)
    probe = PsdExtension(lambda_min_m=0.02e-3, from_wavelength_m=0.48e-3)
    with pytest.raises(ValueError, match="PSD nodes per window"):
        surface_tail(q[:-1], C, probe)
    with pytest.raises(ValueError, match="no window with a finite spectrum"):
        surface_tail(q, np.full_like(C, np.nan), probe)
    with pytest.raises(ValueError, match="does not reach the trusted end"):
        surface_tail(q, C, PsdExtension(lambda_min_m=0.02e-6, from_wavelength_m=0.05e-3))
    for bad in ((1e-20,), (0.0, 0.5), (1e-20, 1.5), (1e-20, float("nan")), [1e-20, 0.5]):
        with pytest.raises(ValueError, match="PSD extension tail"):
            PsdExtension(0.02e-3, 0.48e-3, tail=bad)


def test_fine_extension_takes_the_configured_tail():
    q = np.geomspace(1e2, 2 * math.pi / 0.24e-3, 40)
    C = np.vstack([lv * 1e-12 * (q / q[0]) ** -3.4 for lv in (0.5, 1.0, 2.0)])
    cfg = {"fine_texture": {"tail": "surface", "from_steps": 4.0, "fit_decades": 0.5}}
    ext = fine_extension(cfg, 0.02e-3, 0.12e-3, q, C)
    assert ext.from_wavelength_m == pytest.approx(0.48e-3) and ext.tail == surface_tail(q, C, ext)
    own = fine_extension({"fine_texture": {**cfg["fine_texture"], "tail": "window"}}, 0.02e-3, 0.12e-3, q, C)
    assert own.tail is None and own.lambda_min_m == 0.02e-3
    with pytest.raises(ValueError, match="tail must be one of surface, window"):
        fine_extension({"fine_texture": {**cfg["fine_texture"], "tail": "median"}}, 0.02e-3, 0.12e-3, q, C)


# ---------------------------------------------------------------------------
# The sub-resolution and pressure ratios at any shift of the master curve
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def window_case():
    """A small self-affine strip's window spectra, the Persson estimate's params and rubber, and its
    shift table at the diagnosis's shifts."""
    from roadtex.diagnosis.micro import estimate_function, shift_table
    from roadtex.friction import estimate as est
    from tests.test_friction_estimate import PARAMS, crop, self_affine_scan

    params = dataclasses.replace(PARAMS, estimators=("persson",))
    spectra = est.window_spectra(crop(self_affine_scan()), params)
    rubber = params.build_rubber()
    cond = {"speed_m_s": 0.05, "sigma0_Pa": 0.2e6, "temperature_C": 25.0}
    nodes = shift_nodes({"shift_range_decades": [-1.0, 1.0], "shift_step_decades": 0.25})
    table = shift_table(estimate_function(spectra, cond, params, rubber), nodes)
    return spectra, cond, params, rubber, nodes, table


def test_ratio_table_is_the_extended_estimate_at_every_computed_shift(window_case):
    """The continued estimate at a shifted master curve is the estimate of the continued spectra at that
    shift (not the unshifted ratio times the shifted estimate), computed only where a prediction asks."""
    from roadtex.diagnosis.micro import estimate_function
    from roadtex.diagnosis.micro_records import ratio_shift_nodes, ratio_table

    spectra, cond, params, rubber, nodes, table = window_case
    shifts = ratio_shift_nodes({"ratio_shift_step_decades": 0.5}, nodes)
    np.testing.assert_allclose(shifts, [-1.0, -0.5, 0.0, 0.5, 1.0])
    lgs = np.log10([0.02e-3, 0.06e-3])
    tail = PsdExtension(1e-5, 4 * spectra.dx_m, 0.5)
    changed = [estimate_function(spectra, cond, params, rubber,
                                 extension=dataclasses.replace(tail, lambda_min_m=10.0 ** lg)) for lg in lgs]
    ratio = ratio_table(table, changed, lgs, shifts)
    assert ratio.evaluated == 0  # nothing away from the study's shift until asked
    np.testing.assert_allclose(table(0.0) * ratio(lgs[0]), changed[0](0.0), rtol=1e-12)
    assert ratio.evaluated == 0
    for k, lg in enumerate(lgs):
        for d in (-1.0, 0.5):
            np.testing.assert_allclose(table(d) * ratio(lg, d), changed[k](d), rtol=1e-9)
    assert ratio.evaluated == 4
    # The continuation matters at each reduced speed differently: a shift-independent ratio would be wrong.
    frozen = table(0.5) * ratio(lgs[0])
    assert np.max(np.abs(frozen / changed[0](0.5) - 1.0)) > 0.01
    # Between computed shifts and nodes: log-linear in both, within the two ends.
    mid = ratio(0.5 * (lgs[0] + lgs[1]), 0.25)
    ends = np.vstack([ratio(lg, d) for lg in lgs for d in (0.0, 0.5)])
    assert np.all(mid >= ends.min(axis=0) - 1e-12) and np.all(mid <= ends.max(axis=0) + 1e-12)
    np.testing.assert_allclose(mid, np.sqrt(np.sqrt(np.prod(ends, axis=0))), rtol=1e-12)
    # Per-position shifts (a warm-up's temperatures along the run) and clamping beyond the shifts.
    d = np.linspace(-0.5, 1.5, table.mu.shape[1])
    along = ratio(lgs[1], d)
    for i in (0, d.size - 1):
        np.testing.assert_allclose(along[i], ratio(lgs[1], min(d[i], 1.0))[i], rtol=1e-12)


def test_ratio_table_refuses_what_it_cannot_use(window_case):
    from roadtex.diagnosis.micro import MicroRecord, RatioTable, ShiftTable
    from roadtex.diagnosis.micro_records import ratio_shift_nodes

    zero = ShiftTable(np.array([-5.0, -4.0]), np.ones((2, 3)))
    with pytest.raises(ValueError, match="0 among them"):
        RatioTable(zero, [0.5, 1.0], lambda k, j: np.ones(3))
    bad = RatioTable(zero, [0.0, 1.0], lambda k, j: np.ones(4))
    with pytest.raises(ValueError, match="shape"):
        bad(-4.5, 0.5)
    # A shift table given as a record's ratio is one that does not depend on the shift.
    rec = MicroRecord("s", 1.0, 1.0, np.arange(3.0), np.ones(3), ShiftTable(np.array([-1.0, 1.0]), np.ones((2, 3))),
                      20.0, 20.0, 20.0, fine=zero)
    assert isinstance(rec.fine, RatioTable)
    np.testing.assert_array_equal(rec.fine(-4.5, 0.7), zero(-4.5))
    nodes = window_case[4]
    with pytest.raises(ValueError, match="ratio_shift_step_decades"):
        ratio_shift_nodes({"ratio_shift_step_decades": 0.3}, nodes)
    with pytest.raises(ValueError, match="ratio_shift_step_decades"):
        ratio_shift_nodes({"ratio_shift_step_decades": 0.0}, nodes)
