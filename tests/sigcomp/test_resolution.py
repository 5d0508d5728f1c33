"""The period that resolves a resonance (smcid.sigcomp._resolution)."""

import math

import pytest

from smcid._common.errors import DataError
from smcid.sigcomp._resolution import MAX_SAMPLES, RESOLUTION_FRACTION, resolving_length


@pytest.mark.parametrize(
    ("f", "zeta", "fs", "expected"),
    [(60.0, 0.05, 1000.0, 1024), (15.0, 0.02, 1000.0, 8192), (200.0, 0.2, 4000.0, 256)],
)
def test_the_shortest_power_of_two_whose_bins_resolve_the_half_power_width(f, zeta, fs, expected):
    choice = resolving_length(f, fs_hz=fs, damping=zeta)
    width = 2 * zeta * f
    assert choice.n_samples == expected
    assert choice.half_power_width_hz == pytest.approx(width)
    assert choice.resolution_hz == pytest.approx(fs / expected)
    assert fs / expected <= RESOLUTION_FRACTION * width < fs / (expected / 2)  # the shortest
    assert choice.bins_across >= 1 / RESOLUTION_FRACTION
    assert choice.to_dict()["n_samples"] == expected


def test_the_statement_gives_the_figures():
    text = resolving_length(60.0, fs_hz=1000.0, damping=0.05).statement()
    assert "resolving 60 Hz (damping 0.05, half-power width 6 Hz): period 1024 samples" in text
    spacing = float(text.split("bin spacing ")[1].split(" Hz")[0])
    assert spacing == pytest.approx(1000.0 / 1024, rel=1e-3)


def test_a_given_period_is_checked_not_replaced():
    assert resolving_length(60.0, fs_hz=1000.0, damping=0.05, n_samples=4096).n_samples == 4096
    with pytest.raises(DataError, match=r"--n-samples 4096 spaces the bins 0.244 Hz apart.*"
                                        r"give --n-samples 8192 or more"):  # fmt: skip
        resolving_length(15.0, fs_hz=1000.0, damping=0.02, n_samples=4096)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (dict(resolve_hz=600.0, fs_hz=1000.0), r"resolve_hz=600.0 must be in \(0, fs/2 = 500\)"),
        (dict(resolve_hz=math.nan, fs_hz=1000.0), r"resolve_hz=nan must be in"),
        (dict(resolve_hz=50.0, fs_hz=0.0), r"fs_hz=0.0 must be a finite number > 0"),
        (dict(resolve_hz=50.0, fs_hz=1000.0, damping=0.0), r"resolve damping=0.0 must be in"),
        (dict(resolve_hz=50.0, fs_hz=1000.0, band_hz=(60.0, 400.0)), r"outside the sweep's band"),
        (dict(resolve_hz=1e-3, fs_hz=1000.0, damping=1e-3), rf"beyond {MAX_SAMPLES}"),
    ],
)
def test_what_cannot_be_resolved_is_named(args, message):
    resolve_hz = args.pop("resolve_hz")
    with pytest.raises(DataError, match=message):
        resolving_length(resolve_hz, **args)
