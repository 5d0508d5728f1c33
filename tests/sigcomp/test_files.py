"""excitation_files: the signal.csv, signal.json and summary that smcid excite writes."""

import inspect
import io

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.sigcomp import (
    DEFAULT_PROTOCOL_PERIODS,
    ExcitationSignal,
    ReciprocatingProtocol,
    excitation_files,
    load_excitation,
    log_sweep,
    oatsp,
    protocol_summary,
    reciprocating,
    resolving_length,
    signal_summary,
)


def _columns(csv_text):
    return np.genfromtxt(io.StringIO(csv_text), delimiter=",", names=True)


def test_a_signal_summary_counts_its_samples_and_its_extremes():
    signal = oatsp(512, periods=3, warmup=2, fs_hz=500.0, amplitude=2.0, bias=0.5)
    summary = signal_summary(signal)
    assert summary["total_samples"] == 5 * 512
    assert summary["duration_s"] == pytest.approx(5 * 512 / 500.0, rel=1e-12)
    peak = max(summary["u_max"] - 0.5, 0.5 - summary["u_min"])  # the peak of |u - bias| is A
    assert peak == pytest.approx(2.0, rel=1e-9)
    assert summary["u_max"] == pytest.approx(signal.period.max(), rel=1e-12)
    assert "resolution" not in summary


def test_the_files_hold_what_the_summary_says(tmp_path):
    files = excitation_files(log_sweep(8192, f_start_hz=1.0, f_stop_hz=100.0, periods=2))
    table = _columns(files.csv_text)
    assert table.dtype.names == ("time_s", "u")
    assert len(table) == files.summary["total_samples"]
    assert table["u"].max() == pytest.approx(files.summary["u_max"], rel=1e-9)
    path = tmp_path / "signal.json"
    path.write_text(files.json_text, encoding="utf-8")
    read = load_excitation(path)
    assert isinstance(read, ExcitationSignal) and read.kind == "log"
    assert read.total_samples == files.summary["total_samples"]


def test_a_protocol_reference_stays_in_the_range_its_summary_states(tmp_path):
    protocol = reciprocating(0.5, 0.25, n_samples=512, start=0.2, encoder_step=1e-4)
    files = excitation_files(protocol)
    q_ref = _columns(files.csv_text)["q_ref"]
    assert files.summary["protocol"] == "reciprocating"
    assert q_ref.min() >= files.summary["q_ref_min"] - 1e-12
    assert q_ref.max() <= files.summary["q_ref_max"] + 1e-12
    assert q_ref.max() > files.summary["start"] + 0.5  # the offsets do lift the strokes
    assert files.summary["periods"] == files.summary["strokes"] * protocol.periods_per_stroke
    path = tmp_path / "signal.json"
    path.write_text(files.json_text, encoding="utf-8")
    assert isinstance(load_excitation(path), ReciprocatingProtocol)


def test_the_protocol_plans_16_periods_by_default_over_at_least_8_strokes():
    # The one place the default lives: smcid excite leaves --periods to it (docs/protocol.md).
    default = inspect.signature(reciprocating).parameters["periods"].default
    assert default == DEFAULT_PROTOCOL_PERIODS == 16
    protocol = reciprocating(0.5, 0.25, n_samples=512)
    assert protocol.periods == 16 and protocol.strokes == 8


def test_a_resolution_choice_is_recorded_in_the_summary():
    choice = resolving_length(30.0, fs_hz=1000.0)
    summary = protocol_summary(
        reciprocating(12.0, 0.5, n_samples=choice.n_samples, periods=8), choice
    )
    assert summary["resolution"] == choice.to_dict()
    assert summary["n_samples"] == choice.n_samples


def test_the_summary_is_a_copy():
    files = excitation_files(oatsp(256, periods=1, warmup=0))
    files.to_dict()["kind"] = "changed"
    assert files.summary["kind"] == "oatsp"


def test_anything_else_is_refused_by_name():
    with pytest.raises(DataError, match=r"not ndarray"):
        excitation_files(np.zeros(4))
