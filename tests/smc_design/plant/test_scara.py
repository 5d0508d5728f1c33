"""SCARA dynamics against analytic truth: structure, energy, round trips, a symbolic Lagrangian."""

import numpy as np
import pytest
import sympy as sp

from smcid._common.errors import DataError
from smcid.smc_design.plant._params import load_scara_params
from smcid.smc_design.plant._scara import ScaraModel
from smcid.smc_design.plant._simulate import simulate
from smcid.smc_design.plant._trajectory import quintic_joint


@pytest.fixture(scope="module")
def params():
    return load_scara_params()


@pytest.fixture(scope="module")
def model(params):
    return ScaraModel(params, payload_kg=3.0)


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    q = np.vstack([rng.uniform(-np.pi, np.pi, (2, n)), rng.uniform(0, 0.4, (1, n)),
                   rng.uniform(-np.pi, np.pi, (1, n))])  # fmt: skip
    return q, rng.normal(0, 2, (4, n)), rng.normal(0, 5, (4, n))


def test_mass_matrix_is_symmetric_positive_definite(model):
    q, _, _ = _random_states(200)
    m = np.moveaxis(model.mass_matrix(q), -1, 0)
    np.testing.assert_array_equal(m, np.swapaxes(m, 1, 2))
    assert np.min(np.linalg.eigvalsh(m)) > 0.0


def test_mdot_minus_2c_is_skew_symmetric(model):
    q, dq, _ = _random_states(50, seed=1)
    eps = 1e-6
    mdot = (model.mass_matrix(q + eps * dq) - model.mass_matrix(q - eps * dq)) / (2 * eps)
    n = mdot - 2.0 * model.coriolis_matrix(q, dq)
    np.testing.assert_allclose(n + np.swapaxes(n, 0, 1), 0.0, atol=1e-7)


def test_coriolis_matrix_times_velocity_is_coriolis_forces(model):
    q, dq, _ = _random_states(20, seed=2)
    cdq = np.einsum("ij...,j...->i...", model.coriolis_matrix(q, dq), dq)
    np.testing.assert_allclose(cdq, model.coriolis_forces(q, dq), atol=1e-12)


def test_forward_of_inverse_dynamics_round_trips(model):
    q, dq, ddq = _random_states(100, seed=3)
    u = model.input_for(q, dq, ddq)
    np.testing.assert_allclose(model.forward_dynamics(q, dq, u), ddq, atol=1e-10)
    np.testing.assert_allclose(model.forward_dynamics(q[:, 0], dq[:, 0], u[:, 0]), ddq[:, 0],
                               atol=1e-10)  # fmt: skip


def test_gravity_acts_on_axis3_only_with_payload(params):
    for payload in (0.0, 8.0):
        g = ScaraModel(params, payload_kg=payload).gravity(np.zeros(4))
        assert g.tolist() == pytest.approx([0.0, 0.0, -9.8 * (2.5 + payload), 0.0])


def test_energy_is_conserved_without_friction_and_input(params):
    lossless = params.replace(
        link_viscosity=0 * params.link_viscosity,
        motor_damping=0 * params.motor_damping,
        emf_constant=0 * params.emf_constant,
        coulomb_friction=0 * params.coulomb_friction,
        # without a holding force axis 3 falls hundreds of metres in 10 s, and its kinetic and
        # potential energy (~1e4 J) cancel to ~1 J: round-off, not the model, would dominate.
        # Gravity's own consistency is checked against the Lagrangian below.
        gravity_m_s2=0.0,
    )
    model = ScaraModel(lossless, payload_kg=3.0)

    class Zero:
        def reset(self, n_batch=None):
            pass

        def __call__(self, t_s, q, dq, qd, dqd, ddqd):
            return np.zeros_like(q)

    hold = quintic_joint(np.zeros(4), np.zeros(4), 1.0)
    q0, dq0 = np.array([0.3, 1.0, 0.1, 0.2]), np.array([2.0, -3.0, -0.5, 5.0])
    run = simulate(model, Zero(), hold, t_end_s=10.0, q0=q0, dq0=dq0, substeps=8,
                   u_limit_v=np.inf)  # fmt: skip
    energy = model.energy(run.q, run.dq)
    assert np.max(np.abs(energy - energy[0])) <= 1e-8 * np.max(np.abs(energy))
    assert np.ptp(run.q[1]) > 1.0  # the arm really moved (coupled motion, not a trivial case)


def test_axis_models_are_the_diagonal_of_the_reflected_dynamics(model):
    q = np.array([0.1, 0.7, 0.2, 0.0])
    axes = model.axis_models(q)
    assert [a.name for a in axes] == ["axis1", "axis2", "axis3", "axis4"]
    jm = model.mass_matrix(q) + np.diag(model.reflected_inertia)
    for i, axis in enumerate(axes):
        assert axis.J == pytest.approx(jm[i, i], rel=1e-14)
        # a single axis moving at constant speed: u·k = B·v + Fc (tanh saturated) + G
        v = np.zeros(4)
        v[i] = 1.0
        u = model.input_for(q, v, np.zeros(4))
        expected = axis.B + axis.Fc * np.tanh(1.0 / model.params.coulomb_smoothing_velocity[i])
        expected += model.gravity(q)[i]
        assert u[i] * axis.k == pytest.approx(expected, rel=1e-12)


def test_payload_must_be_non_negative(params):
    with pytest.raises(DataError, match=r"payload_kg=-1.0 must be a finite number >= 0"):
        ScaraModel(params, payload_kg=-1.0)


def test_axis_models_need_a_single_pose(model):
    with pytest.raises(DataError, match=r"q shape \(4, 2\) must be \(4,\)"):
        model.axis_models(np.zeros((4, 2)))


def _symbolic_dynamics():
    """M, C(q, dq) dq and G of the SCARA from its Lagrangian, derived independently with sympy."""
    q = sp.symbols("q1:5")
    dq = sp.symbols("dq1:5")
    m1, m2, m34, l1, l2, lc1, lc2, i1, i2, i4, g = sp.symbols("m1 m2 m34 l1 l2 lc1 lc2 I1 I2 I4 g")
    t = sp.Symbol("t")
    qt = [sp.Function(f"x{i}")(t) for i in range(4)]
    th1, th12 = qt[0], qt[0] + qt[1]

    def point_ke(mass, x, y, z):
        return mass * (sp.diff(x, t) ** 2 + sp.diff(y, t) ** 2 + sp.diff(z, t) ** 2) / 2

    ke = point_ke(m1, lc1 * sp.cos(th1), lc1 * sp.sin(th1), 0) + i1 * sp.diff(th1, t) ** 2 / 2
    ke += point_ke(
        m2, l1 * sp.cos(th1) + lc2 * sp.cos(th12), l1 * sp.sin(th1) + lc2 * sp.sin(th12), 0
    )
    ke += i2 * sp.diff(th12, t) ** 2 / 2
    tool_x = l1 * sp.cos(th1) + l2 * sp.cos(th12)
    tool_y = l1 * sp.sin(th1) + l2 * sp.sin(th12)
    ke += point_ke(m34, tool_x, tool_y, -qt[2])  # d3 points down
    ke += i4 * sp.diff(th12 - qt[3], t) ** 2 / 2
    pe = m34 * g * (-qt[2])
    lag = ke - pe
    subs_d = {sp.diff(qt[i], t): dq[i] for i in range(4)}
    subs_q = {qt[i]: q[i] for i in range(4)}
    eqs = []
    for i in range(4):
        e = sp.diff(sp.diff(lag, sp.diff(qt[i], t)), t) - sp.diff(lag, qt[i])
        eqs.append(e)
    dd = [sp.diff(qt[i], t, 2) for i in range(4)]
    mass = sp.Matrix(4, 4, lambda i, j: sp.expand(eqs[i]).coeff(dd[j]))
    rest = [sp.expand(eqs[i] - sum(mass[i, j] * dd[j] for j in range(4))) for i in range(4)]

    def to_syms(expr):
        return sp.simplify(expr.subs(subs_d).subs(subs_q))

    mass = mass.applyfunc(to_syms)
    rest = [to_syms(r) for r in rest]
    grav = [sp.simplify(r.subs(dict.fromkeys(dq, 0))) for r in rest]
    cor = [sp.simplify(r - gr) for r, gr in zip(rest, grav, strict=True)]
    syms = (q, dq, m1, m2, m34, l1, l2, lc1, lc2, i1, i2, i4, g)
    return (sp.lambdify(syms, mass, "numpy"), sp.lambdify(syms, cor, "numpy"),
            sp.lambdify(syms, grav, "numpy"))  # fmt: skip


def test_dynamics_agree_with_symbolic_lagrangian(params):
    mass_f, cor_f, grav_f = _symbolic_dynamics()
    model = ScaraModel(params, payload_kg=5.0)
    p = params
    consts = (p.link_mass_kg[0], p.link_mass_kg[1], p.link_mass_kg[2] + p.link_mass_kg[3] + 5.0,
              p.link_length_m[0], p.link_length_m[1], p.com_distance_m[0], p.com_distance_m[1],
              p.link_inertia_kgm2[0], p.link_inertia_kgm2[1], p.link_inertia_kgm2[3],
              p.gravity_m_s2)  # fmt: skip
    q, dq, _ = _random_states(25, seed=4)
    for k in range(q.shape[1]):
        args = (q[:, k], dq[:, k], *consts)
        np.testing.assert_allclose(model.mass_matrix(q[:, k]), np.array(mass_f(*args), float),
                                   rtol=0, atol=1e-10)  # fmt: skip
        np.testing.assert_allclose(model.coriolis_forces(q[:, k], dq[:, k]),
                                   np.array(cor_f(*args), float), rtol=0, atol=1e-10)  # fmt: skip
        np.testing.assert_allclose(model.gravity(q[:, k]), np.array(grav_f(*args), float),
                                   rtol=0, atol=1e-10)  # fmt: skip
