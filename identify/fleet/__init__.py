"""identify.fleet: identify thousands of logs of a fleet of robots and watch their axes drift.

Inputs: :func:`read_manifest` (MANIFEST.csv, one :class:`ManifestEntry` per log) and
:func:`read_fleet_config` (fleet.json: a :class:`FleetConfig` of :class:`ModelConfig` per robot
model; :func:`read_model_log` is the one log-reading call). Running: :func:`plan` pairs logs
with models, :func:`identify_fleet` identifies them serially or on a Dask client from
:func:`dask_client`, one :func:`process_log` per log, into a :class:`FleetStore` (SQLite).
Drift: :func:`analyse_drift` gives a :class:`DriftReport` with its :class:`Alarm` list (the
detector is :func:`cusum`, its limits :func:`false_alarm_probability`);
:func:`fleet_report_html` renders it. :class:`SyntheticFleet` and :class:`Drift` simulate a
fleet for tests and benchmarks. Names load on use.
"""

from smcid_common.lazy import lazy_namespace

__all__, __getattr__, __dir__ = lazy_namespace(
    __name__,
    {
        "ManifestEntry": "manifest",
        "read_manifest": "manifest",
        "AxisConfig": "config",
        "ModelConfig": "config",
        "FleetConfig": "config",
        "read_fleet_config": "config",
        "read_model_log": "config",
        "FleetStore": "store",
        "LogTask": "runner",
        "RunSummary": "runner",
        "plan": "runner",
        "process_log": "runner",
        "identify_fleet": "runner",
        "dask_client": "runner",
        "false_alarm_probability": "cusum",
        "analyse_drift": "drift",
        "DriftReport": "drift",
        "Alarm": "drift",
        "fleet_report_html": "report",
        "SyntheticFleet": "synthetic",
        "Drift": "synthetic",
    },
)
