"""The test signal of a log: given, or the sidecar beside it (smcid.identify.excitation_for_log)."""

import pytest

from smcid._common.errors import DataError
from smcid.identify import excitation_for_log, find_sidecar
from smcid.sigcomp import oatsp, signal_to_json


@pytest.fixture
def signal_text():
    return signal_to_json(oatsp(n_samples=256, fs_hz=1000.0, amplitude=1.0, periods=2))


def test_the_log_s_own_sidecar_comes_before_the_folder_s(tmp_path, signal_text):
    log = tmp_path / "axis1.csv"
    assert find_sidecar(log) is None
    (tmp_path / "signal.json").write_text(signal_text)
    assert find_sidecar(log) == tmp_path / "signal.json"
    (tmp_path / "axis1.signal.json").write_text(signal_text)
    assert find_sidecar(log) == tmp_path / "axis1.signal.json"


def test_a_sidecar_found_is_used_and_said(tmp_path, signal_text):
    (tmp_path / "axis1.signal.json").write_text(signal_text)
    signal, notes = excitation_for_log(tmp_path / "axis1.csv")
    assert signal.n_samples == 256
    assert notes == (f"using the excitation sidecar {tmp_path / 'axis1.signal.json'}",)


def test_idim_looks_for_no_sidecar(tmp_path, signal_text):
    (tmp_path / "axis1.signal.json").write_text(signal_text)
    assert excitation_for_log(tmp_path / "axis1.csv", method="idim") == (None, ())


def test_an_unreadable_sidecar_is_ignored_with_a_warning_but_a_given_file_is_an_error(tmp_path):
    bad = tmp_path / "axis1.signal.json"
    bad.write_text("{not json")
    signal, notes = excitation_for_log(tmp_path / "axis1.csv")
    assert signal is None
    assert notes[0].startswith(f"Warning: ignoring the sidecar {bad}: ")
    with pytest.raises(DataError):
        excitation_for_log(tmp_path / "axis1.csv", excitation=bad)
