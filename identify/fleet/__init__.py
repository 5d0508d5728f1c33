"""smcid.identify.fleet: identify thousands of logs of a fleet of robots and watch their axes drift.

Inputs: :func:`read_manifest` (MANIFEST.csv, one :class:`ManifestEntry` per log) and
:func:`load_fleet_config` (fleet.json: a :class:`FleetConfig` of :class:`ModelConfig` per robot
model; :func:`save_fleet_config` writes one; :func:`read_model_log` is the one log-reading
call). Running: :func:`plan` pairs logs
with models, :func:`identify_fleet` identifies them serially or on a Dask client from
:func:`dask_client`, one :func:`process_log` per log, into a :class:`FleetStore` (SQLite).
Drift: :func:`analyse_drift` gives a :class:`DriftReport` with its :class:`Alarm` list (the
detector is :func:`cusum`, its limits :func:`false_alarm_probability`);
:func:`fleet_report_html` renders it. :class:`SyntheticFleet` and :class:`Drift` simulate a
fleet for tests and benchmarks. Names load on use.
"""

from smcid._common.lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "ManifestEntry": "_manifest",
        "read_manifest": "_manifest",
        "AxisConfig": "_config",
        "ModelConfig": "_config",
        "FleetConfig": "_config",
        "load_fleet_config": "_config",
        "save_fleet_config": "_config",
        "read_model_log": "_config",
        "FleetStore": "_store",
        "LogTask": "_runner",
        "RunSummary": "_runner",
        "plan": "_runner",
        "process_log": "_runner",
        "identify_fleet": "_runner",
        "dask_client": "_runner",
        "false_alarm_probability": "_cusum",
        "analyse_drift": "_drift",
        "DriftReport": "_drift",
        "Alarm": "_drift",
        "fleet_report_html": "_report",
        "SyntheticFleet": "_synthetic",
        "Drift": "_synthetic",
    },
)
