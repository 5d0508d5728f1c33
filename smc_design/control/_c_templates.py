"""The C99 text of the exported controller, with ``$name`` slots :mod:`export_c` fills in.

The header declares the state struct and the two calls; the source holds the gain table and
the law of :class:`~smcid.smc_design.control._smc.SlidingModeController` in the same order of
floating-point operations; ``LAW_CODE``, ``LOCALS`` and ``UPDATE_CODE`` are the law-specific
part of the step (keyed by :data:`LAWS`: the three variants, and ``"smc-layer"`` for the
boundary-layer ``smc``); the harness is compiled only for testing from Python.
"""

from string import Template

#: The laws a step can run: the relay variants, the continuous dead zone, the boundary layer.
LAWS = ("smc-plain", "smc-deadzone", "smc", "smc-layer")

HARNESS = """\
/* Batch harness for testing smcid_controller.c from Python (not part of the export). */
#include <stddef.h>
#include "smcid_controller.h"

int smcid_harness_axes(void) { return SMCID_AXES; }
int smcid_harness_real_size(void) { return (int)sizeof(SMCID_REAL); }
size_t smcid_harness_state_size(void) { return sizeof(smcid_controller); }

void smcid_harness_init(smcid_controller *c, long n_batch)
{
    long b;
    for (b = 0; b < n_batch; ++b) {
        smcid_init(&c[b]);
    }
}

void smcid_harness_step(smcid_controller *c, long n_batch, const SMCID_REAL *q,
                        const SMCID_REAL *dq, const SMCID_REAL *qd, const SMCID_REAL *dqd,
                        const SMCID_REAL *ddqd, SMCID_REAL *u)
{
    long b;
    for (b = 0; b < n_batch; ++b) {
        const long k = b * SMCID_AXES;
        smcid_step(&c[b], q + k, dq + k, qd + k, dqd + k, ddqd + k, u + k);
    }
}

void smcid_harness_state(const smcid_controller *c, long n_batch, SMCID_REAL *s,
                         unsigned char *sliding, unsigned char *branch, SMCID_REAL *w)
{
    long b;
    int i;
    for (b = 0; b < n_batch; ++b) {
        for (i = 0; i < SMCID_AXES; ++i) {
            s[b * SMCID_AXES + i] = c[b].s[i];
            sliding[b * SMCID_AXES + i] = c[b].sliding[i];
            branch[b * SMCID_AXES + i] = c[b].branch[i];
#if SMCID_LOAD_ESTIMATE
            w[b * SMCID_AXES + i] = c[b].w[i];
#else
            w[b * SMCID_AXES + i] = (SMCID_REAL)0;
#endif
        }
    }
}
"""

HEADER = Template(
    """\
/*
 * smcid_controller.h -- sliding-mode controller exported by smcid (smcid.smc_design.control).
 *
 * Generator:   ${generator}
 * Gains file:  ${source}
 * SHA-256:     ${sha256}
 * Schema:      ${schema}
 * Convention:  ${convention}
 * Variant:     ${variant}
 * Law:         ${law}
 * Real type:   ${real} by default (-DSMCID_REAL=float or -DSMCID_REAL=double overrides)
 * Hierarchy:   on (axis 0 highest); design margin ${margin}
 * Sampling:    designed for a controller period of ${periods}
 * Axes:        ${axes}
 * Rates:       the sampled-data band holds for moves within, per axis,
${rates}
 *
 * Call smcid_init() once, then smcid_step() every controller period with q in rad (m on a
 * linear axis), dq in rad/s (m/s), ddq in rad/s^2 (m/s^2); u comes out unsaturated, in
 * ${output_unit}.
 * C99, no dynamic memory, only <math.h>. Regenerate rather than edit.
 */
#ifndef SMCID_CONTROLLER_H
#define SMCID_CONTROLLER_H

#ifndef SMCID_REAL
#define SMCID_REAL ${real}
#endif

/* SMCID_REAL_IS_FLOAT: 1 for float, 0 for double; any other type is rejected. */
#define SMCID_KIND_float 1
#define SMCID_KIND_double 2
#define SMCID_KIND_CAT_(a, b) a##b
#define SMCID_KIND_(t) SMCID_KIND_CAT_(SMCID_KIND_, t)
#if SMCID_KIND_(SMCID_REAL) == 1
#define SMCID_REAL_IS_FLOAT 1
#elif SMCID_KIND_(SMCID_REAL) == 2
#define SMCID_REAL_IS_FLOAT 0
#else
#error "SMCID_REAL must be double or float"
#endif

#define SMCID_AXES ${n_axes}
/* 1 when the law keeps a load estimate w[] in the struct (the boundary-layer smc). */
#define SMCID_LOAD_ESTIMATE ${load_estimate}
/* 1 when the law estimates q and dq from q with a velocity observer (a quantized encoder);
   dq[] is then read only on the first step, which starts the estimate there. */
#define SMCID_OBSERVER ${observer}

/* Bits of smcid_controller.branch[i]: the switching decisions of the last step. */
${bits}

#ifdef __cplusplus
extern "C" {
#endif

typedef struct smcid_controller {
    SMCID_REAL s[SMCID_AXES];             /* last sliding variable s = c*e + de/dt */
#if SMCID_LOAD_ESTIMATE
    SMCID_REAL w[SMCID_AXES];             /* load estimate / k, ${unit}, in [w_min, w_max] */
#endif
#if SMCID_OBSERVER
    SMCID_REAL qh[SMCID_AXES];            /* observer: position estimate */
    SMCID_REAL vh[SMCID_AXES];            /* observer: velocity estimate */
    SMCID_REAL dh[SMCID_AXES];            /* observer: the force the model misses / k, ${unit} */
    SMCID_REAL u_prev[SMCID_AXES];        /* the last output, clipped to the drive limit */
    unsigned char started;                /* 0 until the first step */
#endif
    unsigned char sliding[SMCID_AXES];    /* 1 once the axis has entered sliding mode (latched) */
    unsigned char branch[SMCID_AXES];     /* SMCID_BRANCH_* bits of the last step */
} smcid_controller;

/* Clear the hierarchy latch (and start the load estimate at w0) before a run. */
void smcid_init(smcid_controller *c);

/* One controller sample: u[i] for every axis from the state and the reference. */
void smcid_step(smcid_controller *c, const SMCID_REAL q[], const SMCID_REAL dq[],
                const SMCID_REAL qd[], const SMCID_REAL dqd[], const SMCID_REAL ddqd[],
                SMCID_REAL u[]);

#ifdef __cplusplus
}
#endif

#endif /* SMCID_CONTROLLER_H */
"""
)

SOURCE = Template(
    """\
/*
 * smcid_controller.c -- generated by smcid from the gains described in smcid_controller.h.
 * Variant ${variant}: ${law_text}
 * Every variant adds the term in s, -s_gain*s. Before an axis slides it gets u = -kp*e.
 */
#include <math.h>

#include "smcid_controller.h"

#if SMCID_REAL_IS_FLOAT
#define SMCID_LIT(x) x##f
#define SMCID_FABS(x) fabsf(x)
#else
#define SMCID_LIT(x) x
#define SMCID_FABS(x) fabs(x)
#endif

typedef struct smcid_axis_gains {
${members}
} smcid_axis_gains;

static const smcid_axis_gains smcid_gains[SMCID_AXES] = {
${table}
};

void smcid_init(smcid_controller *c)
{
    int i;
    for (i = 0; i < SMCID_AXES; ++i) {
        c->s[i] = SMCID_LIT(0.0);
#if SMCID_LOAD_ESTIMATE
        c->w[i] = smcid_gains[i].w0;
#endif
#if SMCID_OBSERVER
        c->qh[i] = SMCID_LIT(0.0);
        c->vh[i] = SMCID_LIT(0.0);
        c->dh[i] = smcid_gains[i].w0;
        c->u_prev[i] = SMCID_LIT(0.0);
#endif
        c->sliding[i] = 0u;
        c->branch[i] = 0u;
    }
#if SMCID_OBSERVER
    c->started = 0u;
#endif
}

void smcid_step(smcid_controller *c, const SMCID_REAL q[], const SMCID_REAL dq[],
                const SMCID_REAL qd[], const SMCID_REAL dqd[], const SMCID_REAL ddqd[],
                SMCID_REAL u[])
{
    /* Axis i may enter sliding mode once every higher axis slides with |s| < eps; entry
       latches so a brief kick on a higher axis does not send it back to P control. */
    int allowed = 1;
    int i;
    for (i = 0; i < SMCID_AXES; ++i) {
        const smcid_axis_gains *g = &smcid_gains[i];
        SMCID_REAL qr = q[i], vr = dq[i];
${reading}        const SMCID_REAL e = qr - qd[i];
        const SMCID_REAL de = vr - dqd[i];
        const SMCID_REAL s = g->c * e + de;
        const int pos = s > SMCID_LIT(0.0);
        const int converging = s * e > SMCID_LIT(0.0);
        const int beta_pos = s * dqd[i] > SMCID_LIT(0.0);
        const int gamma_pos = s * ddqd[i] > SMCID_LIT(0.0);
        const int inside = SMCID_FABS(s) < g->eps;
        unsigned int bits = 0u;
        SMCID_REAL phi_f, u_smc;
${locals}${law_code}\
        if (allowed) {
            c->sliding[i] = 1u;
        }
        allowed = allowed && c->sliding[i] && inside;
${update_code}\
        bits |= pos ? SMCID_BRANCH_S_POS : 0u;
        bits |= converging ? SMCID_BRANCH_SE_POS : 0u;
        bits |= beta_pos ? SMCID_BRANCH_S_DQD_POS : 0u;
        bits |= gamma_pos ? SMCID_BRANCH_S_DDQD_POS : 0u;
        bits |= inside ? SMCID_BRANCH_INSIDE_EPS : 0u;
        c->s[i] = s;
        c->branch[i] = (unsigned char)bits;
        u[i] = c->sliding[i] ? u_smc : -g->kp * e;
${store}    }
${finish}}
"""
)

_RELAY_TERMS = """\
        phi_f = m1 + (pos ? g->m2_pos : g->m2_neg) * SMCID_FABS(e);
        u_smc = (converging ? g->alpha_pos : g->alpha_neg) * e + phi_f
                + (beta_pos ? g->beta_pos : g->beta_neg) * dqd[i]
                + (gamma_pos ? g->gamma_pos : g->gamma_neg) * ddqd[i];
        u_smc = u_smc - g->s_gain * s;
"""

LAW_TEXT = {
    "smc-plain": "u = phi_alpha*e + phi_f + phi_beta*dq_d + phi_gamma*ddq_d\n"
    " * (Eq. 13), phi_f = M1 + M2*|e|, every phi picked by the sign of its switching product\n"
    ' * (M1 by Eq. 14); a product that is exactly 0 takes the "otherwise" branch.',
    "smc-deadzone": "Eq. 13-14 with M1 -> M1d while D = |s|/sqrt(c^2+1) < dead_zone\n"
    ' * (Eq. 16); a switching product that is exactly 0 takes the "otherwise" branch.',
    "smc": "Eq. 13 with the continuous dead zone of Fig. 18, M1 = center -+ M(D);\n"
    ' * a switching product that is exactly 0 takes the "otherwise" branch.',
    "smc-layer": "the boundary layer |s| < phi. Outside it Eq. 13-14 exactly; inside\n"
    " * every relay is a saturation r = clip(s/phi, -1, 1) about its branch midpoint and the\n"
    " * disturbance term clip(w - slope*s, P, N) is centred on the load estimate w, which\n"
    " * integrates s (clamped to [w_min, w_max]) while the axis slides inside the layer.",
}

LAW_CODE = {
    "smc-plain": """\
        m1 = converging ? (pos ? g->m1l_pos : g->m1l_neg) : (pos ? g->m1s_pos : g->m1s_neg);
"""
    + _RELAY_TERMS,
    "smc-deadzone": """\
        distance = SMCID_FABS(s) / g->norm;
        if (distance < g->dead_zone) {
            m1 = pos ? g->m1d_pos : g->m1d_neg;
            bits |= SMCID_BRANCH_DEAD_ZONE;
        } else {
            m1 = converging ? (pos ? g->m1l_pos : g->m1l_neg) : (pos ? g->m1s_pos : g->m1s_neg);
        }
"""
    + _RELAY_TERMS,
    "smc": """\
        /* Continuous dead zone (Fig. 18): magnitude ML below DL, MH above DH, linear between. */
        distance = SMCID_FABS(s) / g->norm;
        weight = (distance - g->dl) / g->width;
        if (weight < SMCID_LIT(0.0)) {
            weight = SMCID_LIT(0.0);
        } else if (weight > SMCID_LIT(1.0)) {
            weight = SMCID_LIT(1.0);
        }
        magnitude = g->ml + g->rise * weight;
        m1 = pos ? g->center - magnitude : g->center + magnitude;
        if (distance < g->dh) {
            bits |= SMCID_BRANCH_DEAD_ZONE;
        }
"""
    + _RELAY_TERMS,
    "smc-layer": """\
        /* Near rest a velocity error within one encoder count per sample is count flicker
           (not when the velocity is the observer's). */
        s_law = s;
        if (SMCID_FABS(s) < g->phi && SMCID_FABS(e) <= g->rest_band$not_observed) {
            stepped = de > g->count_rate ? g->count_rate : de;
            stepped = de < -g->count_rate ? -g->count_rate : stepped;
            s_law = g->c * e + (de - stepped);
        }
        /* Boundary layer: the relays become saturations about their branch midpoints. */
        r = s_law / g->phi;
        r = r < SMCID_LIT(-1.0) ? SMCID_LIT(-1.0) : (r > SMCID_LIT(1.0) ? SMCID_LIT(1.0) : r);
        low = converging ? g->m1l_pos : g->m1s_pos;
        high = converging ? g->m1l_neg : g->m1s_neg;
        abs_e = SMCID_FABS(e);
        phi_f = c->w[i] - g->slope * s_law;
        phi_f = phi_f < low ? low : (phi_f > high ? high : phi_f);
        phi_f = phi_f + (g->m2_mid * abs_e - g->m2_half * r * abs_e);
        u_smc = (g->alpha_mid * e - g->alpha_half * r * abs_e) + phi_f
                + (g->beta_mid * dqd[i] - g->beta_half * r * SMCID_FABS(dqd[i]))
                + (g->gamma_mid * ddqd[i] - g->gamma_half * r * SMCID_FABS(ddqd[i]));
        u_smc = u_smc - g->s_gain * s_law;
        if (SMCID_FABS(s) < g->phi) {
            bits |= SMCID_BRANCH_DEAD_ZONE;
        }
""",
}

LOCALS = {
    "smc-plain": "        SMCID_REAL m1;\n",
    "smc-deadzone": "        SMCID_REAL m1, distance;\n",
    "smc": "        SMCID_REAL m1, distance, weight, magnitude;\n",
    "smc-layer": "        SMCID_REAL s_law, r, low, high, abs_e, stepped;\n",
}

#: The load estimate's step, after the hierarchy latch of the same sample (layer law only).
UPDATE_CODE = {
    "smc-plain": "",
    "smc-deadzone": "",
    "smc": "",
    "smc-layer": """\
        /* Conditional integration: while sliding inside the layer, not at rest within a count. */
        if (c->sliding[i] && SMCID_FABS(s) < g->phi
            && !(SMCID_FABS(e) <= g->resolution && SMCID_FABS(de) <= g->count_rate)) {
            stepped = c->w[i] - g->ki_ts * s_law;
            c->w[i] = stepped < g->w_min ? g->w_min : (stepped > g->w_max ? g->w_max : stepped);
            bits |= SMCID_BRANCH_INTEGRATING;
        }
""",
}


#: Where the rest rule's condition of the layer law takes the observer's exemption.
NOT_OBSERVED = "$not_observed"
NOT_OBSERVED_CODE = " && g->observed == SMCID_LIT(0.0)"

#: The observer's step at the head of an axis' step (docs/method.md §9.15).
OBSERVER_READING = """\
        if (g->observed != SMCID_LIT(0.0)) {
            if (c->started) {
                const SMCID_REAL drive = c->u_prev[i] - c->dh[i];
                const SMCID_REAL q_pred = c->qh[i] + g->obs_tp * c->vh[i] + g->obs_ei * drive;
                const SMCID_REAL v_pred = g->obs_a * c->vh[i] + g->obs_g * drive;
                const SMCID_REAL innovation = q[i] - q_pred;
                c->qh[i] = q_pred + g->obs_lq * innovation;
                c->vh[i] = v_pred + g->obs_lv * innovation;
                c->dh[i] = c->dh[i] + g->obs_ld * innovation;
            } else {
                c->qh[i] = q[i];
                c->vh[i] = dq[i];
            }
            qr = c->qh[i];
            vr = c->vh[i];
        }
"""

#: After an axis' output: the observer's input for the next step, clipped to the drive limit.
OBSERVER_STORE = """\
        c->u_prev[i] = u[i];
        if (g->obs_limited != SMCID_LIT(0.0)) {
            c->u_prev[i] = u[i] > g->obs_u_limit ? g->obs_u_limit : u[i];
            c->u_prev[i] = u[i] < -g->obs_u_limit ? -g->obs_u_limit : c->u_prev[i];
        }
"""

OBSERVER_FINISH = "    c->started = 1u;\n"
