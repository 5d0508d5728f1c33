"""The exported C controller, compiled with cc and run back to back with the Python reference."""

import dataclasses
import re
import shutil
import subprocess

import numpy as np
import pytest

from smcid._common.errors import DataError
from smcid.smc_design.control._export_c import (
    BRANCH_BITS,
    CFLAGS,
    HEADER_NAME,
    SOURCE_NAME,
    CompileError,
    compile_controller,
    export_c,
    generate_c,
)
from smcid.smc_design.control._smc import VARIANTS, SlidingModeController
from smcid.smc_design.design._gains import Branches
from smcid.smc_design.design._gains_json import gains_from_dict
from smcid.smc_design.evaluation._metrics import run_metrics
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import simulate, simulate_batch
from smcid.smc_design.plant._trajectory import paper_trajectory

#: Branch decisions closer than this to a switching surface may differ by rounding (double).
SURFACE_BAND = 1e-9
#: In float, c, e, c·e, de and s each round once (6e-8 each): s is good to ~3e-7 of
#: |c·e| + |de|, so decisions on s within this fraction of those operands may differ.
FLOAT_SURFACE_REL = 5e-7


@pytest.fixture(scope="module")
def scara(scara_params, scara_design):
    """The built-in robot, the paper-sim move and the reference design on its true axis values."""
    return scara_params, paper_trajectory("paper-sim", scara_params), scara_design.design


@pytest.fixture(scope="module")
def build(scara, tmp_path_factory):
    """Compile (variant, real) once per module: ``build(variant, real)``."""
    cache = {}

    def get(variant, real):
        if (variant, real) not in cache:
            out = tmp_path_factory.mktemp(f"c_{variant}_{real}")
            export = generate_c(scara[2], variant=variant)
            cache[variant, real] = compile_controller(export, out, real=real)
        return cache[variant, real]

    return get


def _columns(design, getter):
    return np.array([getter(a) for a in design.axes])


def _random_states(design, n, seed):
    """States around the reference with |e| and |s| log-uniform over the interesting decades.

    |s| spans 1e-5, below the dead zone (~1e-3), to beyond eps (~0.1); 1 % of the axes get |s|
    of 1e-12 to 1e-7 so states within and just outside the rounding band of s = 0 both occur.
    """
    rng = np.random.default_rng(seed)
    c = _columns(design, lambda a: a.c)
    shape = (n, len(design.axes))
    qd = rng.uniform(-2.0, 2.0, shape)
    dqd = rng.normal(0.0, 1.0, shape)
    ddqd = rng.normal(0.0, 10.0, shape)
    e = rng.choice([-1.0, 1.0], shape) * 10.0 ** rng.uniform(-7.0, -1.0, shape)
    s_exp = np.where(
        rng.random(shape) < 0.01, rng.uniform(-12, -7, shape), rng.uniform(-5, 0.5, shape)
    )
    s = rng.choice([-1.0, 1.0], shape) * 10.0**s_exp
    return qd + e, dqd + s - c * e, qd, dqd, ddqd


def _sequences(design, n_batch, n_steps, seed):
    """Smooth runs whose |s| oscillates across eps and 0 so the latch is entered and tested."""
    rng = np.random.default_rng(seed)
    n_axes = len(design.axes)
    c = _columns(design, lambda a: a.c)
    eps = _columns(design, lambda a: a.eps)
    k = np.arange(n_steps)[:, None, None]
    amp = eps * 10.0 ** rng.uniform(-1.0, 1.0, (n_batch, n_axes))
    freq = rng.uniform(0.5, 4.0, (n_batch, n_axes)) / n_steps
    phase = rng.uniform(0.0, 2.0 * np.pi, (n_batch, n_axes))
    s = (
        amp * np.sin(2.0 * np.pi * freq * k + phase)
        + rng.normal(0.0, 0.05, (n_steps, n_batch, n_axes)) * amp
    )
    e = (
        1e-3
        * np.cumsum(rng.normal(0.0, 1.0, (n_steps, n_batch, n_axes)), axis=0)
        / np.sqrt(n_steps)
    )
    t = np.linspace(0.0, 1.0, n_steps)[:, None, None]
    qd = np.sin(2.0 * t + phase) * np.ones((1, n_batch, n_axes))
    dqd = 2.0 * np.cos(2.0 * t + phase) * np.ones((1, n_batch, n_axes))
    ddqd = -4.0 * np.sin(2.0 * t + phase) * np.ones((1, n_batch, n_axes))
    return qd + e, dqd + s - c * e, qd, dqd, ddqd


def _layered(design, variant):
    return variant == "smc" and design.law == "boundary-layer"


def _reference(design, variant, q, dq, qd, dqd, ddqd, sliding=None):
    """Python's decisions from the law's definitions and the distances to the switching surfaces.

    Returns the branch bits, the smallest |e|, |dq_d|, |ddq_d| (whose signs are exact in either
    precision), the smallest distance in s to a surface defined on s, and the operands of s.
    ``sliding`` (the latch after the step) is needed for the boundary-layer ``smc``, whose load
    estimate integrates only while the axis slides inside the layer.
    """
    c = _columns(design, lambda a: a.c)
    norm = np.sqrt(c * c + 1.0)
    e = q - qd
    s = c * e + (dq - dqd)
    distance = np.abs(s) / norm
    eps = _columns(design, lambda a: a.eps)
    bits = (
        (s > 0) * BRANCH_BITS["s_pos"]
        + (s * e > 0) * BRANCH_BITS["se_pos"]
        + (s * dqd > 0) * BRANCH_BITS["s_dqd_pos"]
        + (s * ddqd > 0) * BRANCH_BITS["s_ddqd_pos"]
        + (np.abs(s) < eps) * BRANCH_BITS["inside_eps"]
    )
    sign_gap = np.min([np.abs(e), np.abs(dqd), np.abs(ddqd)], axis=0)
    gaps = [np.abs(s), np.abs(np.abs(s) - eps)]
    if variant == "smc-deadzone":
        width = _columns(design, lambda a: a.dead_zone_D)
        bits = bits + (distance < width) * BRANCH_BITS["dead_zone"]
        gaps.append(np.abs(distance - width) * norm)
    elif variant == "smc":
        dh = _columns(design, lambda a: a.continuous_dead_zone.DH)
        bits = bits + (distance < dh) * BRANCH_BITS["dead_zone"]
        gaps.append(np.abs(distance - dh) * norm)
    if _layered(design, variant):
        # the zone object of a layered design has DH = phi/norm: the bit above is |s| < phi
        phi = _columns(design, lambda a: a.boundary_layer.phi)
        gaps.append(np.abs(np.abs(s) - phi))
        integrating = sliding & (np.abs(s) < phi) & ~((e == 0) & (dq == dqd))
        bits = bits + integrating * BRANCH_BITS["integrating"]
    return bits.astype(np.uint8), sign_gap, np.min(gaps, axis=0), c * np.abs(e) + np.abs(dq - dqd)


def _term_scale(design, e, dqd, ddqd, u):
    """Sum of the magnitudes that add up to u: the scale float rounding is relative to."""

    def biggest(getter):
        return np.maximum(
            np.abs(_columns(design, lambda a: getter(a).pos)),
            np.abs(_columns(design, lambda a: getter(a).neg)),
        )

    return (
        np.abs(u)
        + biggest(lambda a: a.alpha) * np.abs(e)
        + biggest(lambda a: a.beta) * np.abs(dqd)
        + biggest(lambda a: a.gamma) * np.abs(ddqd)
        + _columns(design, lambda a: a.kp_before_sliding) * np.abs(e)
    )


def _u_error(design, real, u_c, u_py, e, dqd, ddqd):
    """|u_c - u_py| in V (double) or relative to the term scale (float), per state and axis."""
    err = np.abs(u_c - u_py)
    return err if real == "double" else err / _term_scale(design, e, dqd, ddqd, u_py)


#: Largest accepted ``_u_error``: 1e-12 V in double, 1e-5 of the term scale in float.
U_TOLERANCE = {"double": 1e-12, "float": 1e-5}
#: Largest accepted difference of the load estimate relative to its clamp's span: the same
#: operations in double; float rounds each step's update once more than Python does.
W_TOLERANCE = {"double": 0.0, "float": 1e-5}


def _w_scale(design):
    return _columns(design, lambda a: a.load_estimate.w_max - a.load_estimate.w_min)


def _rounded(real, arrays):
    dtype = np.float32 if real == "float" else np.float64
    return [np.asarray(x, dtype=dtype).astype(float) for x in arrays]


def _near_surface(real, sign_gap, s_gap, operands):
    band = SURFACE_BAND if real == "double" else SURFACE_BAND + FLOAT_SURFACE_REL * operands
    return (sign_gap < SURFACE_BAND) | (s_gap < band)


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_c_matches_python_on_random_states(scara, build, variant, real):
    design = scara[2]
    n = 100_000
    q, dq, qd, dqd, ddqd = _rounded(real, _random_states(design, n, seed=7))
    compiled = build(variant, real)
    compiled.reset(n)
    u_c = compiled(0.0, q, dq, qd, dqd, ddqd)
    state = compiled.state()
    python = SlidingModeController(design, variant=variant)
    python.reset(n)
    u_py = python(0.0, q, dq, qd, dqd, ddqd)
    bits, *gaps = _reference(design, variant, q, dq, qd, dqd, ddqd, python.sliding)
    # A state near any axis' surface can change the hierarchy of the axes below it: drop it.
    near = np.any(_near_surface(real, *gaps), axis=1)
    kept = ~near
    assert 0 < near.sum() < 0.03 * n, f"{near.sum()} states near a switching surface"
    assert np.array_equal(state.branch[kept], bits[kept])
    assert np.array_equal(state.sliding[kept], python.sliding[kept])
    assert 0.2 < state.sliding.mean() < 0.95, "both P control and sliding must occur"
    for name, bit in BRANCH_BITS.items():
        if name == "dead_zone" and variant == "smc-plain":
            continue
        if name == "integrating" and not _layered(design, variant):
            assert not np.any(state.branch & bit)
            continue
        share = np.mean((bits[kept] & bit) != 0)
        assert 0.01 < share < 0.99, f"branch {name} taken in {share:.3f} of the states only"
    err = _u_error(design, real, u_c, u_py, q - qd, dqd, ddqd)[kept]
    assert err.max() <= U_TOLERANCE[real]


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_c_matches_python_on_stateful_sequences(scara, build, variant, real):
    design = scara[2]
    n_batch, n_steps = 400, 250
    seq = _rounded(real, _sequences(design, n_batch, n_steps, seed=11))
    compiled = build(variant, real)
    python = SlidingModeController(design, variant=variant)
    compiled.reset(n_batch)
    python.reset(n_batch)
    diverged = np.zeros(n_batch, dtype=bool)
    latched_outside = p_control = compared = 0
    eps = _columns(design, lambda a: a.eps)
    for k in range(n_steps):
        q, dq, qd, dqd, ddqd = (x[k] for x in seq)
        u_c = compiled(k * 1e-3, q, dq, qd, dqd, ddqd)
        u_py = python(k * 1e-3, q, dq, qd, dqd, ddqd)
        state = compiled.state()
        bits, *gaps = _reference(design, variant, q, dq, qd, dqd, ddqd, python.sliding)
        # Once a robot's decision was within rounding of a surface its latch may differ for good.
        diverged |= np.any(_near_surface(real, *gaps), axis=1)
        ok = ~diverged
        assert np.array_equal(state.sliding[ok], python.sliding[ok]), f"step {k}"
        assert np.array_equal(state.branch[ok], bits[ok]), f"step {k}"
        err = _u_error(design, real, u_c, u_py, q - qd, dqd, ddqd)[ok]
        assert err.max(initial=0.0) <= U_TOLERANCE[real], f"step {k}"
        if _layered(design, variant):
            w_err = np.abs(state.w - python.load_estimate)[ok] / _w_scale(design)
            assert w_err.max(initial=0.0) <= W_TOLERANCE[real], f"step {k}"
        else:
            assert not np.any(state.w)
        s = python.sliding_variable(q, dq, qd, dqd)
        outside_above = np.cumsum(np.abs(s) >= eps, axis=1) > 0  # some axis <= i is outside
        latched_outside += int(np.sum(python.sliding[:, 1:] & outside_above[:, :-1]))
        p_control += int(np.sum(~python.sliding))
        compared += int(ok.sum())
    assert diverged.sum() < 0.05 * n_batch
    # The latch must really have been exercised: axes kept sliding while a higher one left eps.
    assert latched_outside > 1000 and p_control > 1000 and compared > 0.9 * n_batch * n_steps


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_exact_ties_take_the_negative_branch_like_python(scara, build, variant, real):
    design = scara[2]
    n_axes = len(design.axes)
    zeros = np.zeros((3, n_axes))
    qd = np.array([[0.5] * n_axes, [0.25] * n_axes, [-1.0] * n_axes])
    cases = {
        "s = e = 0": (qd, zeros + 0.3, qd, zeros + 0.3, zeros + 2.0),
        "dqd = ddqd = 0": (qd + 1e-3, zeros - 0.05, qd, zeros, zeros),
    }
    for name, case in cases.items():
        q, dq, qd_, dqd, ddqd = _rounded(real, case)
        compiled = build(variant, real)
        python = SlidingModeController(design, variant=variant)
        compiled.reset(3)
        python.reset(3)
        u_c = compiled(0.0, q, dq, qd_, dqd, ddqd)
        u_py = python(0.0, q, dq, qd_, dqd, ddqd)
        bits = _reference(design, variant, q, dq, qd_, dqd, ddqd, python.sliding)[0]
        assert np.array_equal(compiled.state().branch, bits), name
        err = _u_error(design, real, u_c, u_py, q - qd_, dqd, ddqd)
        assert err.max() <= U_TOLERANCE[real], name


def test_single_robot_shape_and_reset_clear_the_latch(scara, build):
    design = scara[2]
    compiled = build("smc", "double")
    python = SlidingModeController(design, variant="smc")
    traj = scara[1]
    sample = traj.sample(np.array([0.1]))
    qd, dqd, ddqd = (x[:, 0] for x in (sample.q, sample.dq, sample.ddq))
    q, dq = qd + 1e-6, dqd  # |s| well inside eps: the whole hierarchy enters at once
    u = compiled(0.0, q, dq, qd, dqd, ddqd)
    assert u.shape == (4,)
    assert np.array_equal(u, python(0.0, q, dq, qd, dqd, ddqd))
    # the load estimate keeps state: the second step of each agrees too
    assert np.array_equal(compiled(0.0, q, dq, qd, dqd, ddqd), python(0.0, q, dq, qd, dqd, ddqd))
    assert np.array_equal(compiled.state().w, python.load_estimate)
    assert compiled.state().sliding.all()
    compiled.reset()
    assert not compiled.state().sliding.any()
    w0 = [a.load_estimate.w0 for a in design.axes]
    assert np.array_equal(compiled.state().w, w0)
    with pytest.raises(DataError, match="q has 3 axes"):
        compiled(0.0, q[:3], dq[:3], qd[:3], dqd[:3], ddqd[:3])


def _close(a, b, *, rel=0.05, floor=0.0):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.all(np.abs(a - b) <= rel * np.maximum(np.abs(a), np.abs(b)) + floor))


class _Float32Measurements:
    """The Python controller fed what a float DSP sees: every input rounded to float32."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self, n_batch=None):
        self.inner.reset(n_batch)

    def __call__(self, t_s, *signals):
        return self.inner(t_s, *(np.asarray(x, dtype=np.float32).astype(float) for x in signals))


@pytest.mark.parametrize(
    ("variant", "real"),
    [("smc", "double"), ("smc", "float"), ("smc-deadzone", "double"), ("smc-plain", "float")],
)
def test_closed_loop_metrics_match_python_controller(scara, build, variant, real):
    params, traj, design = scara
    plant = ScaraModel(params, payload_kg=8.0)
    python = SlidingModeController(design, variant=variant)
    runs = {
        "python": simulate(plant, python, traj),
        "python_f32": simulate(plant, _Float32Measurements(python), traj),
        "c": simulate(plant, build(variant, real), traj),
    }
    m = {name: run_metrics(run, gains=design, params=params) for name, run in runs.items()}
    assert m["python"].ee_max_error_mm < 5.0, "the reference loop itself must track"
    # The end-effector figures must hold against the double design whatever the build.
    for key in ("ee_max_error_mm", "ee_rms_error_mm"):
        assert _close(getattr(m["c"], key), getattr(m["python"], key)), key
    # Everything against the reference on the same measurements: a float DSP sees positions
    # rounded to float32, which alone moves a chattering axis' peak error by ~10 %. An almost
    # constant u (axis 3 under the continuous dead zone) moves by float ulps only, so two ulps
    # of u per sample is the TV-rate floor a float build cannot resolve below.
    reference = m["python"] if real == "double" else m["python_f32"]
    u_max = np.max(np.abs(runs["python"].u), axis=-1)
    tv_floor = 0.0 if real == "double" else 2.0 * np.spacing(u_max.astype(np.float32)) / 1e-3
    keys = ("ee_max_error_mm", "ee_rms_error_mm", "max_error", "rms_error", "tv_rate")
    for key in (*keys, "sign_changes_per_s"):
        c_value, ref_value = getattr(m["c"], key), getattr(reference, key)
        floor = tv_floor if key == "tv_rate" else 0.0
        assert _close(c_value, ref_value, floor=floor), (key, c_value, ref_value)


def test_generated_code_is_strict_c99_with_only_math_h(scara, tmp_path):
    cc = shutil.which("cc")
    assert cc is not None, "cc is required: the exported C must be compiled in the tests"
    strict = [*CFLAGS, "-Wconversion", "-Wdouble-promotion", "-Wshadow", "-Wstrict-prototypes"]
    for variant in VARIANTS:
        export = generate_c(scara[2], variant=variant)
        for name, text in export.files.items():
            (tmp_path / name).write_text(text)
            includes = re.findall(r"^\s*#\s*include\s*(\S+)", text, flags=re.MULTILINE)
            assert set(includes) <= {"<math.h>", f'"{HEADER_NAME}"'}, includes
            assert not re.search(r"\b(malloc|calloc|realloc|free)\b", text)
            assert not re.search(r"\bstatic\b(?!\s+const)", text), "no mutable global state"
        for real in ("double", "float"):
            # -Wdouble-promotion catches any double literal or function left in a float build.
            done = subprocess.run(
                [
                    cc,
                    *strict,
                    f"-DSMCID_REAL={real}",
                    "-c",
                    str(tmp_path / SOURCE_NAME),
                    "-o",
                    str(tmp_path / "x.o"),
                ],
                capture_output=True,
                text=True,
                check=False,
            )
            assert done.returncode == 0, (variant, real, done.stderr)


def test_real_default_comes_from_the_header_and_other_types_are_rejected(scara, tmp_path):
    export = generate_c(scara[2], variant="smc", real="float")
    assert "#define SMCID_REAL float" in export.header
    assert compile_controller(export, tmp_path / "f").real == "float"
    assert compile_controller(export, tmp_path / "d", real="double").real == "double"
    (tmp_path / "i").mkdir()
    for name, text in export.files.items():
        (tmp_path / "i" / name).write_text(text)
    done = subprocess.run(
        [
            "cc",
            "-std=c99",
            "-DSMCID_REAL=int",
            "-c",
            str(tmp_path / "i" / SOURCE_NAME),
            "-o",
            "/dev/null",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode != 0 and "SMCID_REAL must be double or float" in done.stderr


def test_export_is_deterministic_and_records_provenance(scara, tmp_path):
    import hashlib
    import json

    path = tmp_path / "gains.json"
    path.write_text(json.dumps(scara[2].to_dict()))
    first, second = export_c(path, variant="smc-deadzone"), export_c(path, variant="smc-deadzone")
    assert first.files == second.files
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    for line in ("Gains file:  gains.json", f"SHA-256:     {digest}", "Schema:      smcid.gains/1",
                 "Convention:  e = q - q_d, s = c*e + de/dt", "Variant:     smc-deadzone",
                 "Real type:   double", "#define SMCID_AXES 4"):  # fmt: skip
        assert line in first.header, line
    assert not re.search(r"20\d\d-\d\d-\d\d|\d\d:\d\d:\d\d", first.header + first.source)
    assert first.to_dict()["axes"] == ["axis1", "axis2", "axis3", "axis4"]
    assert generate_c(scara[2], variant="smc").source != first.source


def test_every_gain_is_written_to_round_trip_exactly(scara):
    design = scara[2]
    source = generate_c(design, variant="smc-plain").source
    for axis in design.axes:
        for value in (
            axis.c,
            axis.alpha.pos,
            axis.beta.neg,
            axis.gamma.pos,
            axis.M1L.neg,
            axis.kp_before_sliding,
        ):
            literal = repr(abs(float(value)))
            assert f"SMCID_LIT({literal})" in source
            assert float(literal) == abs(value)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"variant": "pd"}, r"variant='pd' must be one of smc, smc-deadzone, smc-plain"),
        ({"real": "half"}, r"real='half' must be one of double, float"),
    ],
)
def test_bad_options_raise_data_error(scara, kwargs, pattern):
    with pytest.raises(DataError, match=pattern):
        generate_c(scara[2], **kwargs)


def test_non_finite_gain_is_refused_naming_axis_and_key(scara):
    design = scara[2]
    bad = dataclasses.replace(design.axes[1], alpha=Branches(pos=float("nan"), neg=1.0))
    broken = dataclasses.replace(design, axes=(design.axes[0], bad, *design.axes[2:]))
    with pytest.raises(DataError, match=r"axis 'axis2': alpha_pos=nan must be finite"):
        generate_c(broken)


def test_missing_compiler_raises_compile_error(scara, tmp_path):
    with pytest.raises(CompileError, match=r"cc='no-such-cc': C compiler not found"):
        compile_controller(generate_c(scara[2]), tmp_path, cc="no-such-cc")
    with pytest.raises(DataError, match=r"real='quad'"):
        compile_controller(generate_c(scara[2]), tmp_path, real="quad")


def test_compiler_errors_are_reported_in_one_line(scara, tmp_path):
    with pytest.raises(CompileError, match=r"failed \(exit \d+\): .*error"):
        compile_controller(generate_c(scara[2]), tmp_path, extra_sources={"bad.c": "int x = ;\n"})


def test_batch_simulation_with_broadcast_reference_matches_python(scara, build):
    params, traj, design = scara
    plants = [ScaraModel(params, payload_kg=m) for m in (0.0, 8.0)]
    runs = {
        name: simulate_batch(plants, controller, traj)
        for name, controller in (
            ("python", SlidingModeController(design, variant="smc")),
            ("c", build("smc", "double")),
        )
    }
    for i in range(len(plants)):
        py = run_metrics(runs["python"].run(i), gains=design, params=params)
        c = run_metrics(runs["c"].run(i), gains=design, params=params)
        for key in ("ee_max_error_mm", "ee_rms_error_mm", "rms_error", "tv_rate"):
            assert _close(getattr(c, key), getattr(py, key)), (i, key)


def test_names_from_the_gains_file_cannot_break_out_of_comments(scara, tmp_path):
    design = scara[2]
    odd = dataclasses.replace(design.axes[0], name="x */ int oops; /* é")
    export = generate_c(
        dataclasses.replace(design, axes=(odd, *design.axes[1:])), gains_file="g */.json"
    )
    assert "oops" in export.header and "*/ int oops" not in export.header + export.source
    assert compile_controller(export, tmp_path).n_axes == 4


def test_layer_law_closed_loop_is_bit_for_bit_over_the_payloads(scara, build):
    """The boundary-layer smc in double, 0..8 kg on paper-sim: the same inputs, sample by sample."""
    params, traj, design = scara
    robots = [ScaraModel(params, payload_kg=float(m)) for m in range(9)]
    python = SlidingModeController(design, variant="smc")
    compiled = build("smc", "double")
    runs = [simulate_batch(robots, ctrl, traj) for ctrl in (python, compiled)]
    assert np.array_equal(runs[0].u, runs[1].u)
    assert np.array_equal(compiled.state().w, python.load_estimate)
    # the estimate really moved away from its start on the loaded axis 3
    w0 = design.axis("axis3").load_estimate.w0
    assert np.ptp(python.load_estimate[:, 2]) > 0.5 and np.any(python.load_estimate[:, 2] != w0)
    assert np.any(compiled.state().branch & BRANCH_BITS["integrating"])


def test_gains_without_a_layer_export_the_continuous_dead_zone(scara, tmp_path):
    """An older gains file (no smc_law) exports the Fig. 18 law, which C and Python agree on."""
    data = scara[2].to_dict()
    del data["smc_law"]
    old = gains_from_dict(data)
    assert old.law == "continuous-dead-zone"
    export = generate_c(old, variant="smc")
    assert export.law == "smc" and "#define SMCID_LOAD_ESTIMATE 0" in export.header
    assert "continuous dead zone of Fig. 18" in export.source
    compiled = compile_controller(export, tmp_path)
    q, dq, qd, dqd, ddqd = _random_states(old, 20_000, seed=3)
    compiled.reset(20_000)
    python = SlidingModeController(old, variant="smc")
    assert not python.layered
    u_c, u_py = compiled(0.0, q, dq, qd, dqd, ddqd), python(0.0, q, dq, qd, dqd, ddqd)
    assert np.max(np.abs(u_c - u_py)) <= U_TOLERANCE["double"]
    assert not np.any(compiled.state().w)


def test_header_records_the_rates_the_band_was_computed_for(scara):
    export = generate_c(scara[2], variant="smc")
    for axis in scara[2].axes:
        rates = axis.band_rates
        line = f"{axis.name}: |dq_d| <= {rates.dqd_max:.6g}, |ddq_d| <= {rates.ddqd_max:.6g}"
        assert line in export.header
    assert "#define SMCID_LOAD_ESTIMATE 1" in export.header
    assert "SMCID_REAL w[SMCID_AXES];" in export.header
    assert export.to_dict()["law"] == "smc-layer"


def test_layer_law_with_an_encoder_is_bit_for_bit_on_quantized_runs(
    scara, scara_truth_model, tmp_path
):
    """The count-flicker handling near rest in C: quantized closed loop over 0..8 kg, paper-exp."""
    from smcid.smc_design.design._scara_design import design_for_scara
    from smcid.smc_design.plant._simulate import encoder_quantization

    params = scara[0]
    design = design_for_scara(scara_truth_model, params=params, encoder_counts=8192).design
    steps = encoder_quantization(ScaraModel(params), 8192)
    assert [a.load_estimate.resolution for a in design.axes] == pytest.approx(steps)
    compiled = compile_controller(generate_c(design, variant="smc"), tmp_path)
    python = SlidingModeController(design)
    move = paper_trajectory("paper-exp", params)
    robots = [ScaraModel(params, payload_kg=float(m)) for m in (0, 4, 8)]
    runs = [simulate_batch(robots, c, move, quantization=steps) for c in (python, compiled)]
    assert np.array_equal(runs[0].u, runs[1].u)
    assert np.array_equal(compiled.state().w, python.load_estimate)


def test_the_term_in_s_is_exported_and_matches_python(tmp_path):
    """The torque-mode axis at c = 15 with K: one axis, K > 0, the layer law and smc-plain."""
    from smcid.smc_design.workflows._torque_axis import TorqueAxis, design_torque_axis

    design = design_torque_axis(TorqueAxis(), c=15.0, s_gain="auto")
    assert design.axes[0].s_gain > 0.5
    rng = np.random.default_rng(21)
    n = 5000
    phi = design.axes[0].boundary_layer.phi
    q, dq = rng.normal(0, phi / 15, (n, 1)), rng.normal(0, 3 * phi, (n, 1))
    qd, dqd, ddqd = (rng.normal(0, 1, (n, 1)) for _ in range(3))
    for variant in ("smc", "smc-plain"):
        export = generate_c(design, variant=variant)
        assert "g->s_gain" in export.source
        compiled = compile_controller(export, tmp_path / variant)
        python = SlidingModeController(design, variant=variant)
        compiled.reset(n)
        python.reset(n)
        for _ in range(3):  # three steps: the estimate's state carries over
            u_c = compiled(0.0, qd + q, dqd + dq, qd, dqd, ddqd)
            u_py = python(0.0, qd + q, dqd + dq, qd, dqd, ddqd)
            assert np.array_equal(u_c, u_py), variant
