"""Optional dependencies: without an extra, the feature that needs it is one line naming it."""

import sys

import numpy as np
import pytest
from click.testing import CliRunner

from smcid._common.extras import MissingExtraError, require
from smcid.cli import main


def test_a_missing_module_names_its_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    with pytest.raises(MissingExtraError) as caught:
        require("pyarrow", extra="formats", purpose="reading a Parquet log")
    assert str(caught.value) == (
        "reading a Parquet log needs pyarrow, which is not installed: pip install 'smcid[formats]'"
    )


def test_an_unknown_extra_is_a_programming_error():
    with pytest.raises(ValueError, match="extra='gui' is not one of formats, fleet"):
        require("json", extra="gui", purpose="x")


def test_identify_of_a_parquet_log_without_pyarrow_is_one_line(tmp_path, monkeypatch):
    pytest.importorskip("pyarrow")  # the test extra installs it: the file is written with it
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = np.arange(2000) / 1000.0
    log = tmp_path / "log.parquet"
    pq.write_table(pa.table({"time_s": t, "u": np.sin(t), "q": np.cos(t)}), log)
    for name in [m for m in sys.modules if m == "pyarrow" or m.startswith("pyarrow.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    result = CliRunner().invoke(
        main, ["identify", str(log), "--input-col", "u", "--output-col", "q"]
    )
    assert result.exit_code == 1
    assert result.stderr == (
        f"Error: {log}: reading a Parquet log needs pyarrow, which is not installed: "
        "pip install 'smcid[formats]'\n"
    )


def test_a_fleet_on_workers_without_dask_is_one_line(monkeypatch):
    from smcid.identify.fleet._runner import dask_client

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'smcid\[fleet\]'"):
        with dask_client(workers=1):
            pass
