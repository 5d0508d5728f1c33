"""IDIM's data-driven cut-off on short logs: raised to what the log's length allows, or refused."""

import numpy as np
import pytest

from smcid._common.errors import InsufficientExcitationError
from smcid.identify._bandwidth import MAX_CUTOFF_SHARE, choose_cutoff
from smcid.identify._estimate import identify_axis
from smcid.identify._idim import lowest_cutoff_hz
from smcid.identify._logs import AxisLog


def _log(n: int, *, seed: int = 0, step: float = 1e-4) -> AxisLog:
    """A first-order axis (J = 0.2, B = 1.3, k = 1) driven by white noise, quantized position."""
    rng = np.random.default_rng(seed)
    fs, ts = 1000.0, 1e-3
    u = rng.standard_normal(n)
    a = np.exp(-1.3 * ts / 0.2)
    v = np.zeros(n)
    for i in range(1, n):
        v[i] = a * v[i - 1] + (1 - a) / 1.3 * u[i - 1]
    q = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * ts)])
    q = np.round(q / step) * step
    return AxisLog(
        name="axis1",
        u=u,
        y=q,
        output_kind="position",
        linear=False,
        input_unit="V",
        fs_hz=fs,
        t0_s=0.0,
        warnings=(),
        jitter=0.0,
    )


def test_a_noisy_short_log_raises_the_cut_off_to_what_its_length_allows():
    log = _log(3000, step=3e-3)  # a coarse encoder: the noise wants a band below 13 Hz
    free = choose_cutoff(log.y, log.u, fs_hz=log.fs_hz, output_kind="position")
    lowest = 2 * lowest_cutoff_hz(log.n_samples, log.fs_hz)  # edges take half the log
    assert free.cutoff_hz < lowest  # the noise alone would want a narrower band
    raised = choose_cutoff(log.y, log.u, fs_hz=log.fs_hz, output_kind="position", lowest_hz=lowest)
    assert raised.cutoff_hz == lowest and raised.limited_by == "log length"
    model = identify_axis(log, method="idim", friction=False)
    assert any("IDIM cut-off was raised to" in w for w in model.warnings)


def test_a_log_too_short_for_the_highest_data_driven_cut_off_is_refused():
    n = int(2 * lowest_cutoff_hz(1, 1000.0) / (MAX_CUTOFF_SHARE * 1000.0)) - 1
    with pytest.raises(InsufficientExcitationError, match=f"{n} samples are too short for IDIM"):
        identify_axis(_log(n), method="idim", friction=False)
