"""Hostile JSON through every command that reads one: model.json, gains.json, signal.json.

Every case must fail the same clean way: exit 1 (data) or 2 (click usage), exactly one
``Error: ...`` line on stderr naming the problem, nothing on stdout, no output written and the
input file byte-for-byte unchanged (hashed before and after). ``CliRunner`` turns an escaped
exception into ``result.exception``; anything but ``SystemExit`` there is a traceback.
"""

import copy
import hashlib
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from smcid.cli import main
from smcid.sigcomp._signals import oatsp

#: Raw file contents no loader may choke on, each with a fragment the message must contain.
GARBAGE = {
    "malformed": (b"{not json", "not valid JSON"),
    "empty": (b"", "not valid JSON"),
    "list": (b"[1, 2]", "got list"),
    "number": (b"3.5", "got float"),
    "null": (b"null", "got NoneType"),
    "not-utf8": (b"\xff\xfe\x00{}", "not UTF-8"),
    "utf8-bom": (b'\xef\xbb\xbf{"schema": 1}', "BOM"),
    "too-deep": (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    "overlong-int": (b'{"a": 1' + b"0" * 5000 + b"}", "not valid JSON"),
}


@pytest.fixture(scope="module")
def model_dict(scara_truth_model):
    """The built-in SCARA's true per-axis values at the paper-sim start, 1 % stderrs."""
    return scara_truth_model.to_dict()


@pytest.fixture(scope="module")
def gains_dict(scara_design):
    return scara_design.design.to_dict()


@pytest.fixture(scope="module")
def signal_dict():
    return oatsp(256, 64, periods=2, warmup=1).to_dict()


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory):
    """A short open-loop position log (time_s,u,q) that every column option can read."""
    rng = np.random.default_rng(0)
    n, fs = 768, 1000.0
    u = rng.standard_normal(n)
    q = np.cumsum(np.cumsum(u)) / fs**2
    path = tmp_path_factory.mktemp("log") / "log.csv"
    rows = [
        f"{i / fs:.6f},{ui:.17g},{qi:.17g}" for i, (ui, qi) in enumerate(zip(u, q, strict=True))
    ]
    path.write_text("time_s,u,q\n" + "\n".join(rows) + "\n", encoding="utf-8")
    return path


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _edit(base, edit):
    data = copy.deepcopy(base)
    edit(data)
    return json.dumps(data).encode()


def _axis(index, key, value, sub=None):
    def edit(data):
        target = data["axes"][index] if sub is None else data["axes"][index][sub]
        target[key] = value

    return edit


def _drop(index, key, sub=None):
    def edit(data):
        target = data["axes"][index] if sub is None else data["axes"][index][sub]
        del target[key]

    return edit


def _top(key, value):
    return lambda data: data.update({key: value})


def _swap(index, key):
    """Exchange the two branches of a gain: a tampered file that breaks Eq. 15's sign pattern."""

    def edit(data):
        gain = data["axes"][index][key]
        first, second = gain
        gain[first], gain[second] = gain[second], gain[first]

    return edit


def _dup_first(data):
    data["axes"][1] = copy.deepcopy(data["axes"][0])


def _huge_int(key):
    """Replace the first ``"key": <number>`` with a 400-digit integer (too big for a float)."""

    def to_text(base):
        text = json.dumps(base)
        head, _, tail = text.partition(f'"{key}": ')
        number_end = min(i for i in (tail.find(","), tail.find("}")) if i >= 0)
        return (head + f'"{key}": 1' + "0" * 400 + tail[number_end:]).encode()

    return to_text


# --- model.json: smcid design and smcid bode ----------------------------------------------------

MODEL_CASES = {
    "schema-2": (_top("schema", "smcid.model/2"), "schema='smcid.model/2' must be 'smcid.model/1'"),
    "no-schema": (lambda d: d.pop("schema"), "schema=None must be"),
    "missing-J": (_drop(1, "J"), "axis 'axis2' is missing key(s) J"),
    "missing-B_stderr": (_drop(2, "B_stderr"), "axis 'axis3' is missing key(s) B_stderr"),
    "missing-name": (_drop(0, "name"), "axes[0]: name=None must be a non-empty string"),
    "J-negative": (_axis(0, "J", -1.0), "axis 'axis1': J=-1.0 must be > 0"),
    "J-zero": (_axis(0, "J", 0), "axis 'axis1': J=0 must be > 0"),
    "J-nan": (_axis(1, "J", math.nan), "axis 'axis2': J=nan must be a finite number"),
    "J-inf": (_axis(0, "J", math.inf), "J=inf must be a finite number"),
    "J-minus-inf": (_axis(0, "J", -math.inf), "J=-inf must be a finite number"),
    "B-nan": (_axis(3, "B", math.nan), "axis 'axis4': B=nan must be a finite number"),
    "B-zero": (_axis(0, "B", 0.0), "B=0.0 must be > 0"),
    "J-string": (_axis(0, "J", "2.0"), "J='2.0' must be a finite number"),
    "J-bool": (_axis(0, "J", True), "J=True must be a finite number"),
    "J-null": (_axis(0, "J", None), "J=None must be a finite number"),
    "J-list": (_axis(0, "J", [1.0]), "J=[1.0] must be a finite number"),
    "k-zero": (_axis(0, "k", 0.0), "k=0.0 must be nonzero"),
    "fs-zero": (_axis(0, "fs_hz", 0.0), "fs_hz=0.0 must be > 0"),
    "J_stderr-negative": (_axis(0, "J_stderr", -0.1), "J_stderr=-0.1 must be >= 0 or null"),
    "J_stderr-string": (_axis(0, "J_stderr", "small"), "J_stderr='small' must be a finite"),
    "fit-nan": (_axis(0, "fit_percent", math.nan), "fit_percent=nan must be a finite number"),
    "n_samples-float": (_axis(0, "n_samples", 4096.5), "n_samples=4096.5 must be an integer"),
    "n_samples-negative": (_axis(0, "n_samples", -1), "n_samples=-1 must be >= 0"),
    "method-unknown": (_axis(0, "method", "magic"), "method='magic' must be one of sigcomp, idim"),
    "name-number": (_axis(0, "name", 7), "axes[0]: name=7 must be a non-empty string"),
    "units-list": (_axis(0, "units", ["kg"]), "units=['kg'] must be an object of strings"),
    "warnings-string": (_axis(0, "warnings", "oops"), "warnings='oops' must be a list"),
    "axis-not-object": (lambda d: d["axes"].insert(0, 3), "axes[0] must be an object, got int"),
    "no-axes": (_top("axes", []), "axes=[] must be a non-empty list"),
    "axes-missing": (lambda d: d.pop("axes"), "model.json is missing key(s) axes"),
    "axes-object": (_top("axes", {"axis1": {}}), "axes={'axis1': {}} must be a non-empty list"),
    "duplicate-axis": (_dup_first, "duplicate axis name(s) axis1"),
    # Bounds: each checked before any work (beyond them the design overflows).
    "k-huge": (_axis(0, "k", 1e308), "k=1e+308 must be nonzero and between 1e-09 and 1e+09"),
    "k-tiny": (_axis(1, "k", 5e-324), "k=5e-324 must be nonzero and between 1e-09 and 1e+09"),
    "J_stderr-huge": (_axis(0, "J_stderr", 1e308), "J_stderr=1e+308 must be >= 0 or null (and"),
    "Fc-huge": (_axis(0, "Fc", -1e300), "Fc=-1e+300 must be at most 1e+12 in size"),
    "fs-tiny": (_axis(0, "fs_hz", 1e-300), "fs_hz=1e-300 must be > 0, in [0.001, 1e+07] Hz"),
}
MODEL_TEXT_CASES = {
    "J-400-digits": (_huge_int("J"), "J=1000000000000000000000000000000000000..."),
    "J-1e999": (
        lambda base: json.dumps(base).replace('"J": ', '"J": 1e999, "x": ', 1).encode(),
        "J=inf must be a finite number",
    ),
    "J-NaN-literal": (
        lambda base: json.dumps(base).replace('"J": ', '"J": NaN, "x": ', 1).encode(),
        "J=nan must be a finite number",
    ),
}


def _model_bytes(model_dict, case):
    if case in GARBAGE:
        return GARBAGE[case]
    if case in MODEL_TEXT_CASES:
        to_text, fragment = MODEL_TEXT_CASES[case]
        return to_text(model_dict), fragment
    edit, fragment = MODEL_CASES[case]
    return _edit(model_dict, edit), fragment


MODEL_CASE_NAMES = [*GARBAGE, *MODEL_CASES, *MODEL_TEXT_CASES]


@pytest.mark.parametrize("case", MODEL_CASE_NAMES)
def test_design_rejects_hostile_model_json(tmp_path, model_dict, case, assert_clean_failure):
    data, fragment = _model_bytes(model_dict, case)
    src = tmp_path / "model.json"
    src.write_bytes(data)
    before = _sha(src)
    out, report = tmp_path / "gains.json", tmp_path / "report.html"
    result = CliRunner().invoke(main, ["design", str(src), "-o", str(out), "--report", str(report)])
    assert_clean_failure(result, fragment)
    assert _sha(src) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.json"]


@pytest.mark.parametrize("case", MODEL_CASE_NAMES)
def test_bode_rejects_hostile_model_json(tmp_path, model_dict, log_csv, case, assert_clean_failure):
    data, fragment = _model_bytes(model_dict, case)
    src = tmp_path / "model.json"
    src.write_bytes(data)
    before, log_before = _sha(src), _sha(log_csv)
    args = ["bode", str(src), str(log_csv), "--input-col", "u", "--output-col", "q"]
    result = CliRunner().invoke(main, [*args, "-o", str(tmp_path / "bode.png")])
    assert_clean_failure(result, fragment)
    assert _sha(src) == before and _sha(log_csv) == log_before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.json"]


def test_null_stderr_is_allowed_but_null_value_is_not(tmp_path, model_dict, assert_clean_failure):
    """stderr fields may be null (undefined); the parameter itself may not."""
    src = tmp_path / "model.json"
    src.write_bytes(_edit(model_dict, _axis(0, "Fc_stderr", None)))
    out = tmp_path / "gains.json"
    result = CliRunner().invoke(main, ["design", str(src), "-o", str(out)])
    assert result.exit_code == 0, result.stderr
    assert json.loads(out.read_text())["schema"] == "smcid.gains/1"
    src.write_bytes(_edit(model_dict, _axis(0, "Fc", None)))
    out.unlink()
    result = CliRunner().invoke(main, ["design", str(src), "-o", str(out)])
    assert_clean_failure(result, "Fc=None must be a finite number")
    assert not out.exists()


def test_huge_but_finite_J_is_refused_before_the_design(tmp_path, model_dict, assert_clean_failure):
    src = tmp_path / "model.json"
    src.write_bytes(_edit(model_dict, _axis(0, "J", 1e308)))
    result = CliRunner().invoke(main, ["design", str(src), "-o", str(tmp_path / "g.json")])
    assert_clean_failure(result, "axis 'axis1': J=1e+308 must be at most 1e+12 in size")
    assert not (tmp_path / "g.json").exists()


def test_a_large_but_plausible_J_is_a_design_error_not_a_crash(
    tmp_path, model_dict, assert_clean_failure
):
    src = tmp_path / "model.json"
    src.write_bytes(_edit(model_dict, _axis(0, "J", 1e12)))
    result = CliRunner().invoke(main, ["design", str(src), "-o", str(tmp_path / "g.json")])
    assert_clean_failure(result, "c < B/J")
    assert not (tmp_path / "g.json").exists()


@pytest.mark.parametrize("command", ["design", "validate", "export-c", "bode", "identify"])
def test_a_directory_or_missing_file_is_a_usage_error(
    tmp_path, log_csv, command, assert_clean_failure
):
    for target, fragment in (
        (tmp_path, "is a directory"),
        (tmp_path / "absent.json", "does not exist"),
    ):
        if command == "identify":
            args = [
                str(log_csv),
                "--input-col",
                "u",
                "--output-col",
                "q",
                "--excitation",
                str(target),
            ]
        elif command == "bode":
            args = [str(target), str(log_csv), "--input-col", "u", "--output-col", "q"]
        else:
            args = [str(target)]
        out = tmp_path / "out"
        result = CliRunner().invoke(main, [command, *args, "-o", str(out)])
        assert_clean_failure(result, fragment, code=2)
        assert not out.exists()


@pytest.mark.parametrize("command", ["design", "validate", "export-c", "bode", "identify"])
@pytest.mark.parametrize(
    ("link", "fragment"),
    [
        ("loop", "is a symlink loop (its links point at each other)"),
        ("dangling", "is a symlink to 'gone.json', which does not exist"),
    ],
)
def test_a_symlink_loop_or_a_dangling_link_as_input_says_so(
    tmp_path, log_csv, command, link, fragment, snapshot, assert_clean_failure
):
    target = tmp_path / "in.json"
    if link == "loop":
        (tmp_path / "other.json").symlink_to(target)
        target.symlink_to(tmp_path / "other.json")
    else:
        target.symlink_to("gone.json")
    columns = ["--input-col", "u", "--output-col", "q"]
    if command == "identify":
        args = [str(log_csv), *columns, "--excitation", str(target)]
    elif command == "bode":
        args = [str(target), str(log_csv), *columns]
    else:
        args = [str(target)]
    before = snapshot(tmp_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, [command, *args, "-o", str(out)])
    assert_clean_failure(result, fragment, code=2)
    assert snapshot(tmp_path) == before


# --- gains.json: smcid validate and smcid export-c ----------------------------------------------

GAINS_CASES = {
    "schema-2": (_top("schema", "smcid.gains/2"), "schema='smcid.gains/2' must be 'smcid.gains/1'"),
    "a-model-file": (_top("schema", "smcid.model/1"), "schema='smcid.model/1' must be"),
    "no-convention": (lambda d: d.pop("convention"), "convention=None must be"),
    "other-convention": (_top("convention", "e = q_d - q"), "convention='e = q_d - q' must be"),
    "no-axes": (_top("axes", []), "axes=[] must be a non-empty list"),
    "missing-c": (_drop(2, "c"), "axis 'axis3' is missing key(s) c"),
    "missing-branch": (_drop(1, "se_pos", "alpha"), "axis 'axis2': alpha is missing key(s) se_pos"),
    "branch-null": (_axis(0, "s_neg", None, "M1L"), "M1L: s_neg=None must be a finite number"),
    "branch-string": (_axis(0, "s_pos", "-1", "M1S"), "M1S: s_pos='-1' must be a finite number"),
    "branch-list": (_axis(0, "alpha", [1.0, 2.0]), "alpha=[1.0, 2.0] must be an object"),
    "c-nan": (_axis(0, "c", math.nan), "axis 'axis1': c=nan must be a finite number"),
    "c-negative": (_axis(0, "c", -15.0), "axis 'axis1': c=-15.0 must be > 0"),
    "c-zero": (_axis(3, "c", 0.0), "axis 'axis4': c=0.0 must be > 0"),
    "c-above-b-over-j": (_axis(0, "c", 1e308), "axis 'axis1': c=1e+308 must be < B_min/J_max="),
    "k-zero": (_axis(0, "k", 0.0), "k=0.0 must be > 0"),
    "k-inf": (_axis(0, "k", math.inf), "k=inf must be a finite number"),
    "eps-zero": (_axis(0, "eps", 0.0), "eps=0.0 must be > 0"),
    "dead-zone-negative": (_axis(0, "dead_zone_D", -1.0), "dead_zone_D=-1.0 must be >= 0"),
    "kp-negative": (_axis(0, "kp_before_sliding", -2.0), "kp_before_sliding=-2.0 must be >= 0"),
    "ts-zero": (_axis(0, "ts_s", 0.0), "ts_s=0.0 must be > 0"),
    "input-unit-unknown": (
        _axis(1, "input_unit", "mA"),
        "axis 'axis2': input_unit='mA' must be one of V, A, N*m, N",
    ),
    "input-unit-number": (_axis(0, "input_unit", 5), "input_unit=5 must be one of V, A"),
    "F-inverted": (
        lambda d: d["axes"][0]["disturbance_bound"].update(F_min=1.0, F_max=-1.0),
        "F_max=-1.0 must be >= F_min=1.0",
    ),
    "DH-not-above-DL": (
        lambda d: d["axes"][0]["continuous_dead_zone"].update(DH=0.1, DL=0.1),
        "DH=0.1 must be > DL=0.1",
    ),
    "DL-negative": (_axis(0, "DL", -0.5, "continuous_dead_zone"), "DL=-0.5 must be >= 0"),
    "MH-below-ML": (
        lambda d: d["axes"][0]["continuous_dead_zone"].update(MH=0.1, ML=0.2),
        "MH=0.1 must be >= ML=0.2",
    ),
    "box-inverted": (
        lambda d: d["axes"][0]["uncertainty_box"].update(J_min=2.0, J_max=1.0),
        "J_max=1.0 must be >= J_min=2.0",
    ),
    "box-negative": (_axis(0, "B_min", -1.0, "uncertainty_box"), "B_min=-1.0 must be > 0"),
    "margins-list": (_axis(0, "margins", [0.1]), "margins=[0.1] must be an object"),
    "margin-string": (
        lambda d: d["axes"][0]["margins"].update(alpha_se_pos="big"),
        "margins: alpha_se_pos='big' must be a finite number or null",
    ),
    "M1L-swapped": (_swap(0, "M1L"), "M1L: s_pos="),
    "alpha-swapped": (_swap(2, "alpha"), "axis 'axis3': alpha: se_pos="),
    "duplicate-axis": (_dup_first, "duplicate axis name(s) axis1"),
    "warnings-not-list": (_top("warnings", "none"), "warnings='none' must be a list of strings"),
}


# A tampered file that keeps every branch in order: Eq. 15 re-evaluated from the file's own box,
# envelope, c and k catches it (and a margin that lies about the gains).
def _set(index, key, **values):
    return lambda d: d["axes"][index][key].update(values)


def _scale(index, key, branch, factor):
    def edit(data):
        data["axes"][index][key][branch] *= factor

    return edit


GAINS_CASES.update({
    "alpha-zero": (_set(0, "alpha", se_pos=0.0, se_neg=0.0), "phi_alpha < c(J c - B)/k"),
    "beta-too-big": (_scale(1, "beta", "s_dqd_pos", 1.2), "phi_beta < B/k (beta_s_dqd_pos) fails"),
    "gamma-margin-short": (
        _scale(2, "gamma", "s_ddqd_neg", 1.05 / 1.1),
        "phi_gamma > J/k (gamma_s_ddqd_neg) fails over the file's J/B box and envelope",
    ),
    "M1L-wrong-sign": (_set(0, "M1L", s_pos=-0.3, s_neg=-0.2), "phi_f > F_max/k (M1L_s_neg)"),
    "M1S-inside-envelope": (_set(3, "M1S", s_pos=0.0, s_neg=0.06), "(M1S_s_pos) fails"),
    "MH-too-small": (_set(1, "continuous_dead_zone", MH=0.01), "center - MH < F_min/k (MH_s_pos)"),
    "M1d-short-of-rest": (_set(2, "M1d", s_pos=-0.5), "M1d < F_rest/k (M1d_s_pos) fails"),
    "M2-with-s": (_set(1, "M2", s_pos=0.1, s_neg=0.2), "M2 must oppose s"),
    "margins-lie": (_set(0, "margins", alpha_se_pos=0.5), "margins: alpha_se_pos=0.5 recorded"),
    "margin-claim": (_top("margin", 0.5), "margin 0.1 where 0.5 is required"),
    "required-lie": (_set(0, "margins", required=0.3), "margins: required=0.3 differs"),
    "box-widened": (_scale(0, "uncertainty_box", "B_min", 0.95), "(alpha_se_neg) fails"),
    "J-outside-box": (_set(2, "identified", J=9.0), "identified J=9 is outside the uncertainty"),
    "box-outside-design-box": (_set(2, "design_box", J_max=2.7), "is not inside the design box"),
    "rest-outside-envelope": (_set(2, "rest_bound", F_max=-1.0), "is not inside the disturbance"),
    "no-box": (_drop(1, "uncertainty_box"), "axis 'axis2': no uncertainty_box recorded"),
})  # fmt: skip
# The boundary-layer law's keys: read strictly, and re-checked as the law Eq. 15's proof covers.
GAINS_CASES.update({
    "law-unknown": (_top("smc_law", "sigmoid"), "smc_law='sigmoid' must be one of"),
    "no-layer": (_drop(0, "boundary_layer"), "axis 'axis1' is missing key(s) boundary_layer"),
    "phi-zero": (_axis(0, "phi", 0.0, "boundary_layer"), "boundary_layer: phi=0.0 must be > 0"),
    "rho-one": (_axis(1, "rho", 1.0, "boundary_layer"), "boundary_layer: rho=1.0 must be < 1"),
    "ki-negative": (_axis(2, "ki", -1.0, "load_estimate"), "load_estimate: ki=-1.0 must be >= 0"),
    "w0-outside": (_axis(2, "w0", 0.5, "load_estimate"), "w0=0.5 must be in [w_min, w_max]"),
    "s-gain-negative": (_axis(3, "s_gain", -0.1), "axis 'axis4': s_gain=-0.1 must be >= 0"),
    "rates-nan": (_axis(1, "dqd_max", math.nan, "band_rates"), "band_rates: dqd_max=nan must be"),
    "layer-slope-short": (
        _scale(1, "boundary_layer", "slope", 0.9),
        "axis 'axis2': boundary_layer slope*phi=0.13137 does not reach the farthest",
    ),
    "clamp-widened": (
        _set(2, "load_estimate", w_min=-1.2),
        "axis 'axis3': boundary_layer slope*phi=1.26507 does not reach",
    ),
    "s-gain-over-budget": (_axis(0, "s_gain", 20.0), "boundary_layer slope + s_gain = 25.233"),
    "zone-not-the-layer": (
        _scale(3, "continuous_dead_zone", "DH", 1.01),
        "axis 'axis4': continuous_dead_zone DH=",
    ),
})  # fmt: skip
GAINS_TEXT_CASES = {"c-400-digits": (_huge_int("c"), f"c=1{'0' * 36}...")}
GAINS_CASE_NAMES = [*GARBAGE, *GAINS_CASES, *GAINS_TEXT_CASES]


def _gains_bytes(gains_dict, case):
    if case in GARBAGE:
        return GARBAGE[case]
    if case in GAINS_TEXT_CASES:
        to_text, fragment = GAINS_TEXT_CASES[case]
        return to_text(gains_dict), fragment
    edit, fragment = GAINS_CASES[case]
    return _edit(gains_dict, edit), fragment


@pytest.mark.parametrize("command", ["validate", "export-c"])
@pytest.mark.parametrize("case", GAINS_CASE_NAMES)
def test_gains_readers_reject_hostile_gains_json(
    tmp_path, gains_dict, command, case, assert_clean_failure
):
    data, fragment = _gains_bytes(gains_dict, case)
    src = tmp_path / "gains.json"
    src.write_bytes(data)
    before = _sha(src)
    result = CliRunner().invoke(main, [command, str(src), "-o", str(tmp_path / "out")])
    assert_clean_failure(result, fragment)
    assert _sha(src) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gains.json"]


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (
            _axis(0, "resolution", 1e-46, "load_estimate"),
            "constant resolution=1e-46 rounds to 0 in C float",
        ),
    ],
)
def test_export_c_float_refuses_a_constant_float_cannot_hold(
    tmp_path, gains_dict, edit, fragment, assert_clean_failure
):
    """Not an Eq. 15 row, so the file loads; only the C type cannot hold the constant."""
    src = tmp_path / "gains.json"
    src.write_bytes(_edit(gains_dict, edit))
    before = _sha(src)
    out = tmp_path / "c"
    result = CliRunner().invoke(main, ["export-c", str(src), "--real", "float", "-o", str(out)])
    assert_clean_failure(result, "axis 'axis1'", fragment, "export with --real double")
    assert _sha(src) == before and not out.exists()
    result = CliRunner().invoke(main, ["export-c", str(src), "-o", str(out)])
    assert result.exit_code == 0, result.stderr


def test_untampered_gains_still_load(tmp_path, gains_dict):
    """The checks above must not reject what ``design`` itself writes."""
    src = tmp_path / "gains.json"
    src.write_text(json.dumps(gains_dict), encoding="utf-8")
    result = CliRunner().invoke(main, ["export-c", str(src), "-o", str(tmp_path / "c")])
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "c" / "smcid_controller.c").is_file()


# --- signal.json: smcid identify --excitation ---------------------------------------------------

SIGNAL_CASES = {
    "schema-2": (_top("schema", "smcid.signal/2"), "schema='smcid.signal/2' must be"),
    "no-kind": (lambda d: d.pop("kind"), "signal.json is missing key(s) kind"),
    "kind-unknown": (_top("kind", "chirp"), "kind='chirp' must be one of"),
    "n-string": (_top("n_samples", "256"), "n_samples"),
    "n-odd": (_top("n_samples", 255), "n_samples=255 must be an even integer >= 4"),
    "n-3": (_top("n_samples", 3), "n_samples=3 must be an even integer >= 4"),
    "fs-zero": (_top("fs_hz", 0), "fs_hz=0.0 must be > 0"),
    "fs-nan": (_top("fs_hz", math.nan), "fs_hz=nan must be a finite number"),
    "amplitude-inf": (_top("amplitude", math.inf), "amplitude=inf must be a finite number"),
    "periods-zero": (_top("periods", 0), "periods=0 must be >= 1"),
    "periods-null": (_top("periods", None), "periods"),
    "warmup-negative": (_top("warmup", -1), "warmup=-1 must be >= 0"),
    "stretch-too-big": (_top("stretch", 128), "stretch=128 must be < n_samples/2 = 128"),
    "direction-unknown": (_top("direction", "sideways"), "direction='sideways' must be one of"),
}


def _signal_bytes(signal_dict, case):
    if case in GARBAGE:
        return GARBAGE[case]
    if case == "n-10^12":
        return _edit(signal_dict, _top("n_samples", 10**12)), "n_samples"
    edit, fragment = SIGNAL_CASES[case]
    return _edit(signal_dict, edit), fragment


SIGNAL_CASE_NAMES = [*GARBAGE, *SIGNAL_CASES, "n-10^12"]


@pytest.mark.parametrize("case", SIGNAL_CASE_NAMES)
def test_identify_rejects_hostile_signal_json(
    tmp_path, signal_dict, log_csv, case, assert_clean_failure
):
    data, fragment = _signal_bytes(signal_dict, case)
    src = tmp_path / "signal.json"
    src.write_bytes(data)
    before, log_before = _sha(src), _sha(log_csv)
    args = ["identify", str(log_csv), "--input-col", "u", "--output-col", "q"]
    out = tmp_path / "model.json"
    result = CliRunner().invoke(main, [*args, "--excitation", str(src), "-o", str(out)])
    assert_clean_failure(result, fragment)
    assert _sha(src) == before and _sha(log_csv) == log_before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["signal.json"]


@pytest.mark.parametrize("case", ["not-utf8", "too-deep", "J-nan", "duplicate-axis"])
def test_optional_model_inputs_are_checked_the_same_way(
    tmp_path, model_dict, gains_dict, log_csv, case, assert_clean_failure
):
    """``validate --model`` and ``bode --reference`` read model.json through the same loader."""
    data, fragment = _model_bytes(model_dict, case)
    bad = tmp_path / "model.json"
    bad.write_bytes(data)
    good = tmp_path / "good.json"
    good.write_text(json.dumps(model_dict), encoding="utf-8")
    gains = tmp_path / "gains.json"
    gains.write_text(json.dumps(gains_dict), encoding="utf-8")
    before = {p.name: _sha(p) for p in tmp_path.iterdir()}
    columns = ["--input-col", "u", "--output-col", "q"]
    png = str(tmp_path / "bode.png")
    runs = [
        ["validate", str(gains), "--model", str(bad), "-o", str(tmp_path / "out")],
        ["bode", str(good), str(log_csv), *columns, "--reference", str(bad), "-o", png],
    ]
    for args in runs:
        assert_clean_failure(CliRunner().invoke(main, args), fragment)
    assert {p.name: _sha(p) for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize("command", ["design", "validate"])
def test_an_endless_stream_as_json_is_refused_at_its_bound(
    tmp_path, command, try_mknod, snapshot, assert_clean_failure
):
    """``design /dev/zero``: read at most the bound, then one line; never until memory runs out.

    A zero device made under the test's folder where permitted, else a FIFO fed endlessly.
    """
    import os
    import threading

    source = tmp_path / "zero.json"
    thread = None
    if not try_mknod(source, 1, 5):
        os.mkfifo(source)

        def feed():
            try:
                with open(source, "wb") as out:
                    while True:
                        out.write(b" " * 65536)
            except BrokenPipeError:
                pass

        thread = threading.Thread(target=feed, daemon=True)
        thread.start()
    before = snapshot(tmp_path)
    result = CliRunner().invoke(main, [command, str(source), "-o", str(tmp_path / "out")])
    assert_clean_failure(result, "zero.json: a stream of more than 64 MiB", "read once")
    assert snapshot(tmp_path) == before
    if thread is not None:
        thread.join(timeout=30)
