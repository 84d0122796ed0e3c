/*
 * Dynamics kernel of the CVT: implicit integration of the disc, roller (ball) and sun speeds with the
 * contact forces interpolated from the EHL tables of cvt_fmu/tables.py.  See docs/dynamics.md; the interface
 * (inputs, outputs, state, parameters, design scalars) is declared in cvt_kernel.h.
 *
 * Equations (one roller stands for the N identical ones; F_i, M_i act on the roller at contact i):
 *   J_in  dw_in/dt  = T_in - N sum_in (F y + M n.x)
 *   J_r   dw_r/dt   =        sum_i  (F a + M n.d) - T_bearing(w_r)
 *   J_s   dw_s/dt   =      - N sum_sun (F y + M n.x) - T_sun_bearing(w_s)
 *   J_out dw_out/dt =      - N sum_out (F y + M n.x) - sigma T_shaft
 *   T_shaft = k phi + d (sigma w_out - w_load),   dphi/dt = sigma w_out - w_load
 * with the creep velocity c = w_body y - w_r a and the spin rate s = w_body n.x - w_r n.d of each contact
 * (the steady-state balances of cvt_fmu/steady.py plus the inertia terms).
 *
 * Integration: backward Euler on the speeds (L-stable: the creep dynamics are stiff), trapezoidal twist,
 * the spring torque at the mid-twist.  Multiplying each equation by its mid-step speed makes the discrete
 * energy balance exact: E_in = E_out + slip + spin + bearing + damping + kinetic + elastic, to round-off.
 * The tilt actuator (first-order lag with a rate limit), the clamping law and the film thickness are
 * advanced explicitly at the start of each substep.
 */
#include "cvt_kernel.h"
#include "cvtb.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define MAXC 3
#define NX 4
#define PI_4 0.78539816339744830962
#define LN10 2.30258509299404568402
#define MAX_SUBSTEPS 100000      /* largest number of internal steps in one call (the step is rejected beyond) */
#define MAX_SPEED 1e5            /* [rad/s]: a state beyond it is not credible and the step is rejected */
#define SLIP_MIN_ROLLING 0.5     /* [m/s]: below this rolling speed the creep limit says nothing about traction */

typedef struct {
    int body;                   /* 0 input, 1 output, 2 idler */
    double load_share;
    int nt, nk, nl, nr, nw, ns; /* bulk temperatures, Hertz tilt nodes, load nodes, log10(rho) nodes, beta nodes per
                                   half, speeds */
    double t0, dtemp;           /* the bulk temperature nodes [degC]: start and step */
    int thermal;                /* rho = |v~| / u at each of ns speeds (else rho_hat = kappa |v~| / h, ns = 1) */
    double lu0, dlu, u_min;     /* log10 of the rolling speeds: start and step; the lowest speed [m/s] */
    const double *tilts;        /* [nk] */
    const double *log_loads;    /* [nl] */
    double lr0, dlr, dbeta;     /* log10(rho) grid start and step, beta step */
    const double *log_scalars;  /* [nt][nk][nl][5]: ln of p_max, a_Y, F_lim, kappa, C_h */
    const double *newtonian;    /* [nt][nk][nl][ns][2]: kF, kM */
    const double *table;        /* [nt][nk][nl][ns][2][nr][nw][2][4] */
    const double *temperature;  /* [nt][nk][nl][ns][2][nr][nw][2]: the film's max and mean rise [K] (thermal only) */
    size_t per_table, per_rise; /* the size of one source in each: 2 nr nw 8 and 2 nr nw 2 */
    const double *geometry;     /* [ng][4]: y, a, n.x, n.d */
} Contact;

struct CvtModel {
    int ncontacts;
    Contact contact[MAXC];
    int ng;
    double g0, dg;              /* geometry tilt grid */
    const double *ideal_ratio;  /* [ng], increasing */
    const double *clamping_factor;  /* [ng] axial clamping force / normal force */
    double film_exponent, film_min, fluid_temperature_C;
    int nt;                     /* bulk temperature nodes of the tables (1: the fluid's temperature only) */
    double t0, dtemp;           /* their start and step [degC] */
    const double *log_viscosity;  /* [nt] ln of the kinematic viscosity [mm^2/s] at the nodes (Palmgren bearings) */
    double log_viscosity_soak;  /* its value at fluid_temperature_C (where rb_b and ib_b hold) */
    int warm_up;                /* 1: the thermal network is integrated; 0: every node held at fluid_temperature_C */
    double net[6];              /* capacities C_e, C_o, C_h [J/K]; conductances e-o, o-h, h-ambient [W/K] */
    double n_rollers;
    double j_in, j_roller, j_idler, j_out;
    double shaft_k, shaft_d, out_sign;
    int roller_bearing_kind;    /* 0: thrust T = c0 F_R^x (Carbone eq 10); 1: Palmgren (planetary eqs 18-19) */
    double rb_c0, rb_x, rb_b, rb_c1;    /* Palmgren: T = c0 (b|w|)^x if b|w| >= 2000 else 160 c0, + c1 |P| */
    double ib_c0, ib_x, ib_b;           /* idler (sun) bearing, Palmgren, no load */
    double w_eps;               /* speed [rad/s] below which bearing friction is smoothed to zero */
    int clamp_mode;             /* 0 constant, 1 cam (preload + gain |T_in|), 2 external input, 3 safety factor */
    double fn_const, fn_preload, fn_gain, fn_min, fn_max;
    double clamp_sf;            /* mode 3: the safety factor held, on the capacity table below */
    int cl_nt, cl_nf;           /* mode 3: tilts and forces of the capacity table */
    const double *cl_tilt, *cl_force, *cl_fwd, *cl_rev;
    double act_tau, act_rate;   /* tilt actuator time constant [s] and rate limit [rad/s] */
    double max_creep;
    double max_step;            /* largest internal step [s] */
};

#define CVT_NAME_ITEM(name) #name,
static const char *const INPUT_NAMES[] = {CVT_INPUTS(CVT_NAME_ITEM) NULL};
static const char *const OUTPUT_NAMES[] = {CVT_OUTPUTS(CVT_NAME_ITEM) NULL};
static const char *const STATE_NAMES[] = {CVT_STATES(CVT_NAME_ITEM) NULL};
static const char *const PARAMETER_NAMES[] = {CVT_PARAMETERS(CVT_NAME_ITEM) NULL};
static const char *const DESIGN_NAMES[] = {CVT_DESIGN(CVT_NAME_ITEM) NULL};
static const char *const GRID_NAMES[] = {CVT_GRID(CVT_NAME_ITEM) NULL};
static const char *const DEFERRED_NAMES[] = {CVT_DEFERRED(CVT_NAME_ITEM) NULL};
#define CVT_DEFERRED_ITEM(name) DEFERRED_##name = OUT_##name,  /* each one an output: else it does not compile */
enum { CVT_DEFERRED(CVT_DEFERRED_ITEM) };
#undef CVT_DEFERRED_ITEM
#undef CVT_NAME_ITEM

const char *cvt_layout(int kind, int i) {
    static const char *const *const lists[] = {INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES, PARAMETER_NAMES, DESIGN_NAMES,
                                               GRID_NAMES, DEFERRED_NAMES};
    static const int sizes[] = {CVT_N_INPUT, CVT_N_OUTPUT, CVT_N_STATE, CVT_N_PARAMETER, CVT_N_DESIGN, CVT_N_GRID,
                                (int)(sizeof(DEFERRED_NAMES) / sizeof(DEFERRED_NAMES[0])) - 1};
    if (kind < 0 || kind > CVT_LAYOUT_DEFERRED || i < 0 || i >= sizes[kind]) return NULL;
    return lists[kind][i];
}

int cvt_layout_matches(int kind, const char *names, size_t n) {
    size_t at = 0;
    int i;
    const char *want;
    if (names == NULL) return 0;
    for (i = 0; (want = cvt_layout(kind, i)) != NULL; i++) {
        size_t w = strlen(want);
        if (at + w > n || strncmp(names + at, want, w) != 0 || (at + w < n && names[at + w] != ',')) return 0;
        at += w + 1;
    }
    return i > 0 && at == n + 1;
}

size_t cvt_model_size(void) { return sizeof(CvtModel); }

/* ---------------------------------------------------------------- interpolation helpers */
static int locate(double x, double x0, double dx, int n, double *t) {
    double q = (x - x0) / dx;
    int i;
    if (n < 2) { *t = 0.0; return 0; }
    if (q <= 0.0) { *t = 0.0; return 0; }
    i = (int)q;
    if (i >= n - 1) { *t = 1.0; return n - 2; }
    *t = q - i;
    return i;
}

static int locate_nodes(double x, const double *nodes, int n, double *t) {
    if (n < 2) { *t = 0.0; return 0; }
    return locate(x, nodes[0], nodes[1] - nodes[0], n, t);  /* the nodes are evenly spaced */
}

static double lerp_row(const double *arr, int stride, int k, double t, int idx) {
    return arr[k * stride + idx] * (1.0 - t) + arr[(k + 1) * stride + idx] * t;
}

/* traction force and spin moment of one contact, with d/dc and d/ds, at creep velocity c and spin rate s */
typedef struct { double f, m, fc, fs, mc, ms, pmax, flim; } Traction;

/* Where a contact's (tilt, log load, rolling speed) falls among its table nodes, fixed over a substep (the tilt, the
   normal force and the film are): the Hertz state there (p_max, a_Y, F_lim, kappa, film coefficient: power laws of
   the load in Hertz and film theory, so interpolated in log), the scale of rho (kappa / h, or 1 / u for the thermal
   tables), and the weights of the up to sixteen source tables (four Hertz corners, bilinear in tilt and log load,
   times two speeds, linear in log u: the thermal tables' speeds are a factor 1.5 apart, as close as the heated
   traction's curvature in log u needs; times two bulk temperatures, linear, when the tables have that axis: the
   warm-up). What is combined are the tables' shapes at the contact's own rho and scales:
   combining the corners' forces, each read at its own state, overestimated the spin moment between load nodes a
   factor 2 apart by up to 23 % (M ~ F_lim a_Y is convex in log F). The combination is linear in the tables' data, so
   the sources' Hermite data of the cell a lookup falls in are blended once (the last two cells are kept for the
   next lookups of the substep, which fall in them mostly) and one patch is evaluated. */
typedef struct {
    int nsrc;
    const double *src[16], *rise[16];  /* the source tables: traction, film temperature (thermal only) */
    double wsrc[16], sc[5], scale, kf, km;
    int cell_half[2], cell_i[2], cell_j[2], last;
    double cell[2][2][2][2][4]; /* blended data of the two cells used last: [lr node][beta node][f, m][value, d] */
} Nodes;

static void locate_contact(const Contact *c, double tilt, double log_fn, double u, double u_pow, double film_min,
                           double temp, Nodes *nd) {
    double tk, tl, tu = 0.0, tt = 0.0, sum = 0.0, w[8], wu[2] = {1.0, 0.0};  /* speeds js, js + 1 */
    int n, q, k, l, js = 0, jt = 0, corner[8];  /* the corners' offsets (in [nt][nk][nl] units) */
    k = locate_nodes(tilt, c->tilts, c->nk, &tk);
    l = locate_nodes(log_fn, c->log_loads, c->nl, &tl);
    if (c->nt > 1) jt = locate(temp, c->t0, c->dtemp, c->nt, &tt);  /* held beyond the ends */
    if (c->thermal) {  /* linear in log u between the speeds js and js + 1 (held beyond the ends) */
        js = locate(log10(u > 1e-300 ? u : 1e-300), c->lu0, c->dlu, c->ns, &tu);
        wu[0] = 1.0 - tu;
        wu[1] = tu;
    }
    /* the corners: tilt (bit 0), log load (bit 1), bulk temperature (bit 2) */
    for (n = 0; n < 8; n++) {
        int a = n & 1, b = (n >> 1) & 1, e = n >> 2;
        w[n] = (a ? tk : 1 - tk) * (b ? tl : 1 - tl) * (e ? tt : 1 - tt);
    }
    for (q = 0; q < 5; q++) nd->sc[q] = 0.0;
    for (n = 0; n < 8; n++) {
        int a = n & 1, b = (n >> 1) & 1, e = n >> 2;
        const double *row;
        if (w[n] == 0.0 || (a && c->nk < 2) || (b && c->nl < 2) || (e && c->nt < 2)) { w[n] = 0.0; continue; }
        corner[n] = ((jt + e) * c->nk + k + a) * c->nl + l + b;
        row = c->log_scalars + (size_t)corner[n] * 5;
        for (q = 0; q < 5; q++) nd->sc[q] += w[n] * row[q];
        sum += w[n];
    }
    for (q = 0; q < (c->thermal ? 3 : 5); q++) nd->sc[q] = exp(nd->sc[q] / sum);  /* (thermal: no kappa, C_h) */
    nd->nsrc = 0;
    nd->kf = nd->km = 0.0;
    for (n = 0; n < 8; n++) {
        int j;
        if (w[n] == 0.0) continue;
        for (j = 0; j < 2; j++) {
            double ws = (w[n] / sum) * wu[j];
            size_t idx;
            if (ws == 0.0) continue;
            idx = (size_t)corner[n] * c->ns + js + j;
            nd->src[nd->nsrc] = c->table + idx * c->per_table;
            nd->rise[nd->nsrc] = c->thermal ? c->temperature + idx * c->per_rise : NULL;
            nd->wsrc[nd->nsrc++] = ws;
            nd->kf += ws * c->newtonian[idx * 2];
            nd->km += ws * c->newtonian[idx * 2 + 1];
        }
    }
    if (c->thermal) {
        nd->scale = 1.0 / (u > c->u_min ? u : c->u_min);  /* below the speeds: as at the lowest (slight heating) */
    } else {
        double h = nd->sc[4] * u_pow;
        nd->scale = nd->sc[3] / (h > film_min ? h : film_min);
    }
    nd->cell_half[0] = nd->cell_half[1] = -1;
    nd->last = 0;
}

/* the sources' Hermite data of cell (half, i, j) blended into cell[lr node][beta node][f, m][value, d]: per corner,
   the sixteen sums in registers, in the sources' order (each source's row read once; the two beta nodes of a rho
   node are adjacent in the tables) */
static void blend(const Contact *c, const Nodes *nd, int half, int i, int j, double cell[2][2][2][4]) {
    int n, a;
    for (a = 0; a < 2; a++) {
        size_t at = (((size_t)half * c->nr + i + a) * c->nw + j) * 8;
        double *out = &cell[a][0][0][0];
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0, s6 = 0.0, s7 = 0.0;
        double s8 = 0.0, s9 = 0.0, s10 = 0.0, s11 = 0.0, s12 = 0.0, s13 = 0.0, s14 = 0.0, s15 = 0.0;
        for (n = 0; n < nd->nsrc; n++) {
            const double *p = nd->src[n] + at, w = nd->wsrc[n];
            s0 += w * p[0]; s1 += w * p[1]; s2 += w * p[2]; s3 += w * p[3];
            s4 += w * p[4]; s5 += w * p[5]; s6 += w * p[6]; s7 += w * p[7];
            s8 += w * p[8]; s9 += w * p[9]; s10 += w * p[10]; s11 += w * p[11];
            s12 += w * p[12]; s13 += w * p[13]; s14 += w * p[14]; s15 += w * p[15];
        }
        out[0] = s0; out[1] = s1; out[2] = s2; out[3] = s3; out[4] = s4; out[5] = s5; out[6] = s6; out[7] = s7;
        out[8] = s8; out[9] = s9; out[10] = s10; out[11] = s11; out[12] = s12; out[13] = s13; out[14] = s14;
        out[15] = s15;
    }
}

/* the blended Hermite data of cell (half, i, j): one of the two kept, else blended into the older slot */
static int blended_cell(const Contact *c, Nodes *nd, int half, int i, int j) {
    int slot;
    for (slot = 0; slot < 2; slot++)
        if (nd->cell_half[slot] == half && nd->cell_i[slot] == i && nd->cell_j[slot] == j) {
            nd->last = slot;
            return slot;
        }
    slot = 1 - nd->last;
    blend(c, nd, half, i, j, nd->cell[slot]);
    nd->cell_half[slot] = half; nd->cell_i[slot] = i; nd->cell_j[slot] = j;
    nd->last = slot;
    return slot;
}

/* bicubic Hermite patch of the blended tables: f, m and their derivatives in (log10 rho, beta) */
static void patch(const Contact *c, Nodes *nd, double lr, double beta, double r[6]) {
    int half = beta > PI_4 ? 1 : 0, i, j, q, a, b;
    double bl = beta - half * PI_4, t, u, hold = 0.0;
    double lr_max = c->lr0 + c->dlr * (c->nr - 1);
    double ht[2][2], hu[2][2], dht[2][2], dhu[2][2], t2, t3, u2, u3;
    double (*cell)[2][2][4];
    if (lr > lr_max) { lr = lr_max; hold = 1.0; }
    i = locate(lr, c->lr0, c->dlr, c->nr, &t);
    j = locate(bl, 0.0, c->dbeta, c->nw, &u);
    cell = nd->cell[blended_cell(c, nd, half, i, j)];
    t2 = t * t; t3 = t2 * t; u2 = u * u; u3 = u2 * u;
    ht[0][0] = 2 * t3 - 3 * t2 + 1; ht[0][1] = -2 * t3 + 3 * t2; ht[1][0] = t3 - 2 * t2 + t; ht[1][1] = t3 - t2;
    hu[0][0] = 2 * u3 - 3 * u2 + 1; hu[0][1] = -2 * u3 + 3 * u2; hu[1][0] = u3 - 2 * u2 + u; hu[1][1] = u3 - u2;
    dht[0][0] = 6 * t2 - 6 * t; dht[0][1] = -6 * t2 + 6 * t; dht[1][0] = 3 * t2 - 4 * t + 1; dht[1][1] = 3 * t2 - 2 * t;
    dhu[0][0] = 6 * u2 - 6 * u; dhu[0][1] = -6 * u2 + 6 * u; dhu[1][0] = 3 * u2 - 4 * u + 1; dhu[1][1] = 3 * u2 - 2 * u;
    for (q = 0; q < 2; q++) {
        double v = 0, vt = 0, vu = 0, dx = c->dlr, dy = c->dbeta;
        for (a = 0; a < 2; a++)
            for (b = 0; b < 2; b++) {
                const double *p = cell[a][b][q];
                double g0 = p[0], g1 = p[1] * dx, g2 = p[2] * dy, g3 = p[3] * dx * dy;
                v += ht[0][a] * hu[0][b] * g0 + ht[1][a] * hu[0][b] * g1 + ht[0][a] * hu[1][b] * g2 + ht[1][a] * hu[1][b] * g3;
                vt += dht[0][a] * hu[0][b] * g0 + dht[1][a] * hu[0][b] * g1 + dht[0][a] * hu[1][b] * g2 + dht[1][a] * hu[1][b] * g3;
                vu += ht[0][a] * dhu[0][b] * g0 + ht[1][a] * dhu[0][b] * g1 + ht[0][a] * dhu[1][b] * g2 + ht[1][a] * dhu[1][b] * g3;
            }
        r[3 * q] = v;
        r[3 * q + 1] = (1.0 - hold) * vt / c->dlr;
        r[3 * q + 2] = vu / c->dbeta;
    }
}

/* the traction of a contact from its blended tables at creep velocity cv and spin rate s */
static void traction(const Contact *c, Nodes *nd, double cv, double s, Traction *out) {
    double ay = nd->sc[1], flim = nd->sc[2], sa = s * ay, v2 = cv * cv + sa * sa, v = sqrt(v2);
    double lr = v > 0.0 ? log10(nd->scale * v) : -1e300;
    out->pmax = nd->sc[0];
    out->flim = flim;
    if (lr < c->lr0) {  /* linear (Newtonian, or viscous and elastic) everywhere: F and M linear in c and s */
        double g = flim * nd->scale;
        out->f = g * nd->kf * cv; out->fc = g * nd->kf; out->fs = 0.0;
        out->m = g * nd->km * ay * ay * s; out->ms = g * nd->km * ay * ay; out->mc = 0.0;
        return;
    }
    {
        double C = fabs(cv), S = fabs(s), sgc = cv < 0 ? -1.0 : 1.0, sgs = s < 0 ? -1.0 : 1.0;
        double beta = atan2(C, S * ay), r[6];
        double dlr_dC = C / (v2 * LN10), dlr_dS = S * ay * ay / (v2 * LN10), db_dC = S * ay / v2, db_dS = -C * ay / v2;
        patch(c, nd, lr, beta, r);
        out->f = sgc * flim * r[0];
        out->fc = flim * (r[1] * dlr_dC + r[2] * db_dC);
        out->fs = sgc * sgs * flim * (r[1] * dlr_dS + r[2] * db_dS);
        out->m = sgs * flim * ay * r[3];
        out->mc = sgs * sgc * flim * ay * (r[4] * dlr_dC + r[5] * db_dC);
        out->ms = flim * ay * (r[4] * dlr_dS + r[5] * db_dS);
    }
}

/* the largest |F| [N] of a heated contact from the creep velocity c0 to the limit lim (signed alike) at spin rate s:
   the blended tables' f at each rho node crossed (linear in beta between its nodes), and at both ends. The peak of
   a heated curve is flat: between rho nodes a quarter of a decade apart it is missed by a few tenths of a per cent,
   on the safe side. The curve has one peak (it rises with the creep until the heating turns it down), so the scan
   stops at the first node below the one before it: beyond it, nodes and limit lie lower still. f0: |F| at c0 (the
   caller's, when it has it; else < 0 and it is computed here). */
static double peak_traction(const Contact *c, Nodes *nd, double c0, double f0, double lim, double s) {
    double ay = nd->sc[1], flim = nd->sc[2], sa = fabs(s) * ay, best, lr0, lr1, v, step, before = -1.0;
    Traction t;
    int k, k0, k1;
    if (f0 < 0.0) {
        traction(c, nd, c0, s, &t);
        f0 = fabs(t.f);
    }
    best = f0;
    lr0 = log10(nd->scale * sqrt(c0 * c0 + sa * sa));
    lr1 = log10(nd->scale * sqrt(lim * lim + sa * sa));
    k0 = (int)ceil((lr0 - c->lr0) / c->dlr);
    k1 = (int)floor((lr1 - c->lr0) / c->dlr);
    if (k0 < 0) k0 = 0;
    if (k1 > c->nr - 1) k1 = c->nr - 1;
    /* the sliding speed of the rho nodes, from node to node by their constant ratio */
    v = pow(10.0, c->lr0 + k0 * c->dlr) / nd->scale;
    step = pow(10.0, c->dlr);
    for (k = k0; k <= k1; k++, v *= step) {
        /* the creep whose sliding speed puts it on this rho node, its beta and the nodes around it */
        double cc, beta, bl, u, f = 0.0;
        int half, j, n;
        size_t at;
        if (v <= sa) continue;
        cc = sqrt(v * v - sa * sa);
        beta = atan2(cc, sa);
        half = beta > PI_4 ? 1 : 0;
        bl = beta - half * PI_4;
        j = locate(bl, 0.0, c->dbeta, c->nw, &u);
        at = (((size_t)half * c->nr + k) * c->nw + j) * 8;
        for (n = 0; n < nd->nsrc; n++) {
            const double *p = nd->src[n] + at;
            f += nd->wsrc[n] * ((1.0 - u) * p[0] + u * p[8]);
        }
        if (flim * f > best) best = flim * f;
        if (f < before) return best;  /* past the peak */
        before = f;
    }
    traction(c, nd, lim, s, &t);
    if (fabs(t.f) > best) best = fabs(t.f);
    return best;
}

/* the film's largest mid-plane and area-mean temperature rise [K] at cv, s (bilinear in the thermal tables; 0 for
   the isothermal ones) */
static void film_rise(const Contact *c, const Nodes *nd, double cv, double s, double rise[2]) {
    double ay = nd->sc[1], sa = s * ay, v = sqrt(cv * cv + sa * sa), lr, beta, bl, t, u;
    int half, i, j, n, q;
    rise[0] = rise[1] = 0.0;
    if (!c->thermal || v == 0.0) return;
    lr = log10(nd->scale * v);
    if (lr < c->lr0) lr = c->lr0;
    if (lr > c->lr0 + c->dlr * (c->nr - 1)) lr = c->lr0 + c->dlr * (c->nr - 1);
    beta = atan2(fabs(cv), fabs(sa));
    half = beta > PI_4 ? 1 : 0;
    bl = beta - half * PI_4;
    i = locate(lr, c->lr0, c->dlr, c->nr, &t);
    j = locate(bl, 0.0, c->dbeta, c->nw, &u);
    for (n = 0; n < nd->nsrc; n++) {
        const double *tab = nd->rise[n];
        for (q = 0; q < 2; q++) {
#define T_AT(a, b) tab[(((size_t)half * c->nr + i + (a)) * c->nw + j + (b)) * 2 + q]
            rise[q] += nd->wsrc[n] * ((1 - t) * ((1 - u) * T_AT(0, 0) + u * T_AT(0, 1))
                                      + t * ((1 - u) * T_AT(1, 0) + u * T_AT(1, 1)));
#undef T_AT
        }
    }
}

/* ---------------------------------------------------------------- model pieces */
static double smooth_sign(double w, double eps, double *deriv) {
    double q = sqrt(w * w + eps * eps);
    *deriv = eps * eps / (q * q * q);
    return w / q;
}

/* Palmgren load-independent friction (planetary eq 18): c0 (nu n)^x for nu n >= 2000, else 160 c0 */
static double palmgren0(double c0, double x, double b, double w, double *dw) {
    double nn = b * fabs(w);
    if (nn >= 2000.0) {
        double t = c0 * pow(nn, x);
        *dw = w != 0.0 ? x * t / w : 0.0;
        return t;
    }
    *dw = 0.0;
    return 160.0 * c0;
}

static double ideal_ratio_at(const CvtModel *m, double tilt) {
    double t;
    int k = locate(tilt, m->g0, m->dg, m->ng, &t);
    return m->ideal_ratio[k] * (1 - t) + m->ideal_ratio[k + 1] * t;
}

static double tilt_for_ratio(const CvtModel *m, double r, int *saturated) {
    int lo = 0, hi = m->ng - 1;
    *saturated = 0;
    if (r <= m->ideal_ratio[0]) { *saturated = r < m->ideal_ratio[0] * (1.0 - 1e-12); return m->g0; }
    if (r >= m->ideal_ratio[hi]) { *saturated = r > m->ideal_ratio[hi] * (1.0 + 1e-12); return m->g0 + m->dg * hi; }
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (m->ideal_ratio[mid] <= r) lo = mid; else hi = mid;
    }
    return m->g0 + m->dg * (lo + (r - m->ideal_ratio[lo]) / (m->ideal_ratio[hi] - m->ideal_ratio[lo]));
}

/* normal force of the input contact from the clamping law, limited to the tables' range (*limited set when it was) */
/* clamping mode 3 (cvt_fmu/clamping.py, safety_force): the force whose capacity at the tilt is clamp_sf |T_in| */
static double safety_force(const CvtModel *m, double tilt, double torque) {
    const double *cap = torque >= 0.0 ? m->cl_fwd : m->cl_rev;
    double a, need = m->clamp_sf * fabs(torque), c0, c1;
    int k = 0, j = 0, nf = m->cl_nf;
    while (k < m->cl_nt - 2 && m->cl_tilt[k + 1] <= tilt) k++;
    a = (tilt - m->cl_tilt[k]) / (m->cl_tilt[k + 1] - m->cl_tilt[k]);
    a = a < 0.0 ? 0.0 : a > 1.0 ? 1.0 : a;
#define CAP(jj) ((1.0 - a) * cap[k * nf + (jj)] + a * cap[(k + 1) * nf + (jj)])
    while (j < nf - 2 && CAP(j + 1) < need) j++;
    c0 = CAP(j);
    c1 = CAP(j + 1);
#undef CAP
    return exp(log(m->cl_force[j]) + (need - c0) / (c1 - c0) * (log(m->cl_force[j + 1]) - log(m->cl_force[j])));
}

static double normal_force(const CvtModel *m, const double *in, double tilt, int *limited) {
    double fn = m->clamp_mode == 0 ? m->fn_const
              : m->clamp_mode == 1 ? m->fn_preload + m->fn_gain * fabs(in[IN_input_torque_Nm])
              : m->clamp_mode == 2 ? in[IN_normal_force_command_N] : safety_force(m, tilt, in[IN_input_torque_Nm]);
    *limited = 0;
    if (m->clamp_mode != 0) {
        /* mode 3 below the range clamps harder than it must (the safety factor only rises): not flagged */
        if (fn < m->fn_min) { fn = m->fn_min; *limited = m->clamp_mode != 3; }
        if (fn > m->fn_max) { fn = m->fn_max; *limited = 1; }
    }
    return fn;
}

/* body speed index in the unknown vector: 0 input, 1 roller, 2 idler, 3 output */
static int body_index(int body) { return body == 0 ? 0 : body == 1 ? 3 : 2; }

typedef struct {
    double tilt, log_fn, fn, geo[MAXC][4], u[MAXC], upow[MAXC], w_load, torque_in, w_rel0, twist0, h;
    int fn_limited;
    Nodes nodes[MAXC];
    Traction tr[MAXC];
    double c[MAXC], s[MAXC];
    double bearing_roller, bearing_idler;  /* signed bearing torques opposing the rotation [N m] */
    double bulk, rb_b, ib_b;    /* the contacts' bulk temperature [degC]; the Palmgren b at the oil's viscosity */
    double rb_thrust;           /* thrust bearings (kind 0): their torque, fixed over the substep as the load is */
    int bulk_clamped;           /* the bulk temperature lies outside the tables' nodes (held at the edge) */
} Step;

/* the last step's forces, kept for its deferred outputs: two Steps, so that a step's substeps work in the other and
   a failed step leaves the last one as it was */
struct CvtStep {
    Step st[2];
    int current, pending;       /* the last step's Step; its deferred outputs are not computed yet */
    double state[CVT_N_STATE];  /* the state after it */
};

static void contact_state(const CvtModel *m, const Step *st, const double *x, int i, double *cv, double *s) {
    const double *g = st->geo[i];
    double wb = x[body_index(m->contact[i].body)], wr = x[1];
    *cv = wb * g[0] - wr * g[1];
    *s = wb * g[2] - wr * g[3];
}

/* residual R(x) and Jacobian of the backward-Euler equations; fills the contact and bearing data of st */
static void residual(const CvtModel *m, Step *st, const double *x0, const double *x, double R[NX], double Jac[NX][NX],
                     double noise[NX]) {
    double N = m->n_rollers, h = st->h, jin[NX] = {m->j_in, m->j_roller, m->j_idler, m->j_out}, dsg, t, dt0;
    double load = 0.0, eps = 2.3e-16;
    int i, a, b;
    memset(Jac, 0, sizeof(double) * NX * NX);
    for (a = 0; a < NX; a++) {
        R[a] = jin[a] * (x[a] - x0[a]) / h;
        Jac[a][a] = jin[a] / h;
        noise[a] = eps * jin[a] * (fabs(x[a]) + fabs(x0[a])) / h;
    }
    noise[0] += eps * fabs(st->torque_in);
    if (m->j_idler <= 0.0) { R[2] = x[2]; Jac[2][2] = 1.0; }  /* no idler: its speed stays zero */
    R[0] -= st->torque_in;
    for (i = 0; i < m->ncontacts; i++) {
        const double *g = st->geo[i];
        int ib = body_index(m->contact[i].body);
        Traction *tr = &st->tr[i];
        double dc[NX] = {0}, ds[NX] = {0};
        contact_state(m, st, x, i, &st->c[i], &st->s[i]);
        traction(&m->contact[i], &st->nodes[i], st->c[i], st->s[i], tr);
        dc[ib] = g[0]; dc[1] = -g[1]; ds[ib] = g[2]; ds[1] = -g[3];
        R[ib] += N * (tr->f * g[0] + tr->m * g[2]);
        R[1] -= tr->f * g[1] + tr->m * g[3];
        {
            /* round-off: c and s are differences of surface speeds, amplified by the contact's stiffness */
            double wb = fabs(x[ib]), wr = fabs(x[1]);
            double dcn = eps * (wb * fabs(g[0]) + wr * fabs(g[1])), dsn = eps * (wb * fabs(g[2]) + wr * fabs(g[3]));
            noise[ib] += N * (fabs(tr->fc * g[0] + tr->mc * g[2]) * dcn + fabs(tr->fs * g[0] + tr->ms * g[2]) * dsn
                              + eps * (fabs(tr->f * g[0]) + fabs(tr->m * g[2])));
            noise[1] += fabs(tr->fc * g[1] + tr->mc * g[3]) * dcn + fabs(tr->fs * g[1] + tr->ms * g[3]) * dsn
                        + eps * (fabs(tr->f * g[1]) + fabs(tr->m * g[3]));
        }
        for (b = 0; b < NX; b++) {
            double df = tr->fc * dc[b] + tr->fs * ds[b], dm = tr->mc * dc[b] + tr->ms * ds[b];
            Jac[ib][b] += N * (df * g[0] + dm * g[2]);
            Jac[1][b] -= df * g[1] + dm * g[3];
        }
        load += tr->f;
    }
    /* roller bearing, opposing the roller's rotation */
    dt0 = 0.0;
    if (m->roller_bearing_kind == 0) t = st->rb_thrust;
    else t = palmgren0(m->rb_c0, m->rb_x, st->rb_b, x[1], &dt0) + m->rb_c1 * fabs(load);
    {
        double sg = smooth_sign(x[1], m->w_eps, &dsg);
        st->bearing_roller = t * sg;
        R[1] += t * sg;
        Jac[1][1] += t * dsg + dt0 * sg;
        noise[1] += eps * t;
    }
    st->bearing_idler = 0.0;
    if (m->j_idler > 0.0) {
        double ti = palmgren0(m->ib_c0, m->ib_x, st->ib_b, x[2], &dt0), sg = smooth_sign(x[2], m->w_eps, &dsg);
        st->bearing_idler = ti * sg;
        R[2] += ti * sg;
        Jac[2][2] += ti * dsg + dt0 * sg;
        noise[2] += eps * ti;
    }
    /* compliant output shaft */
    {
        double sig = m->out_sign, wrel = sig * x[3] - st->w_load;
        double twist_mid = st->twist0 + h * (wrel + st->w_rel0) / 4.0;
        double ts = m->shaft_k * twist_mid + m->shaft_d * wrel;
        R[3] += sig * ts;
        Jac[3][3] += m->shaft_k * h / 4.0 + m->shaft_d;
        noise[3] += eps * (fabs(m->shaft_k * twist_mid) + fabs(m->shaft_d * wrel) + m->shaft_d * fabs(st->w_load));
    }
}

static int solve(double A[NX][NX], double b[NX], double x[NX]) {
    int i, j, k, p;
    double M[NX][NX + 1];
    for (i = 0; i < NX; i++) { for (j = 0; j < NX; j++) M[i][j] = A[i][j]; M[i][NX] = b[i]; }
    for (k = 0; k < NX; k++) {
        p = k;
        for (i = k + 1; i < NX; i++) if (fabs(M[i][k]) > fabs(M[p][k])) p = i;
        if (M[p][k] == 0.0 || !isfinite(M[p][k])) return 1;
        if (p != k) for (j = 0; j <= NX; j++) { double t = M[k][j]; M[k][j] = M[p][j]; M[p][j] = t; }
        for (i = k + 1; i < NX; i++) {
            double f = M[i][k] / M[k][k];
            for (j = k; j <= NX; j++) M[i][j] -= f * M[k][j];
        }
    }
    for (i = NX - 1; i >= 0; i--) {
        double s = M[i][NX];
        for (j = i + 1; j < NX; j++) s -= M[i][j] * x[j];
        x[i] = s / M[i][i];
    }
    return 0;
}

static double scaled_norm(const double R[NX], const double scale[NX]) {
    double r = 0.0;
    int a;
    for (a = 0; a < NX; a++) { double q = R[a] / scale[a]; r += q * q; }
    return r;
}

/* tilt actuator: exact first-order lag towards the commanded tilt (target), then the rate limit */
static double actuator(const CvtModel *m, double tilt, double target, double h) {
    double next = m->act_tau > 0.0 ? target + (tilt - target) * exp(-h / m->act_tau) : target;
    if (next - tilt > m->act_rate * h) next = tilt + m->act_rate * h;
    if (tilt - next > m->act_rate * h) next = tilt - m->act_rate * h;
    return next;
}

/* ln of the kinematic viscosity [mm^2/s] at a temperature [degC]: linear between the tables' nodes, held beyond */
static double log_viscosity_at(const CvtModel *m, double temp) {
    double t;
    int k = locate(temp, m->t0, m->dtemp, m->nt, &t);
    return m->nt > 1 ? (1 - t) * m->log_viscosity[k] + t * m->log_viscosity[k + 1] : m->log_viscosity[0];
}

static void prepare(const CvtModel *m, const double *state, const double *in, double tilt, double h, Step *st) {
    int i, q, k;
    double t, thrust;
    st->tilt = tilt;
    st->h = h;
    st->fn = normal_force(m, in, tilt, &st->fn_limited);
    st->log_fn = log10(st->fn);
    st->torque_in = in[IN_input_torque_Nm];
    st->w_load = in[IN_load_speed_rad_s];
    st->twist0 = state[ST_twist];
    st->w_rel0 = m->out_sign * state[ST_w_out] - in[IN_load_speed_rad_s];
    /* the contacts' bulk temperature: the rolling elements' (lagged: from the start of the substep); the bearings'
       viscosity: the oil's, ln(nu) linear between the nodes */
    st->bulk = state[ST_temp_elements];
    st->bulk_clamped = m->nt > 1 && (st->bulk < m->t0 - 1e-9 || st->bulk > m->t0 + m->dtemp * (m->nt - 1) + 1e-9);
    {   /* only the Palmgren bearings read the viscosity */
        double nu = m->nt > 1 && m->roller_bearing_kind == 1
                    ? exp(log_viscosity_at(m, state[ST_temp_oil]) - m->log_viscosity_soak) : 1.0;
        st->rb_b = m->rb_b * nu;
        st->ib_b = m->ib_b * nu;
    }
    k = locate(tilt, m->g0, m->dg, m->ng, &t);
    thrust = 0.0;
    for (i = 0; i < m->ncontacts; i++) {
        for (q = 0; q < 4; q++) st->geo[i][q] = lerp_row(m->contact[i].geometry, 4, k, t, q);
        /* film from the speeds at the start of the substep (lagged: the film changes slowly); the thermal tables
           take the speed itself */
        st->u[i] = 0.5 * (fabs(state[body_index(m->contact[i].body)] * st->geo[i][0])
                          + fabs(state[ST_w_roller] * st->geo[i][1]));
        st->upow[i] = m->contact[i].thermal ? 1.0 : pow(st->u[i], m->film_exponent);
        locate_contact(&m->contact[i], tilt, st->log_fn, st->u[i], st->upow[i], m->film_min, st->bulk, &st->nodes[i]);
        thrust += st->fn * m->contact[i].load_share * st->geo[i][3];
    }
    /* the rollers' thrust bearings, T = c0 F_R^x (Carbone eq 10), under the contacts' thrust */
    st->rb_thrust = m->roller_bearing_kind == 0 ? m->rb_c0 * pow(fabs(thrust), m->rb_x) : 0.0;
}

/* one backward-Euler step of the warm-up's network over h [s] (the tridiagonal system of cvt_warm_up); returns the
   heat rejected to the ambient [J] */
static double warm_step(const double net[6], double temp[3], double qe, double qo, double t_amb, double h) {
    double ce = net[0] / h, co = net[1] / h, ch = net[2] / h, geo = net[3], goh = net[4], ga = net[5];
    double d0 = ce + geo, d1 = co + geo + goh, d2 = ch + goh + ga;
    double r0 = ce * temp[0] + qe, r1 = co * temp[1] + qo, r2 = ch * temp[2] + ga * t_amb;
    /* forward elimination of the sub-diagonal, then back substitution */
    double m1 = geo / d0, d1p = d1 - m1 * geo, r1p = r1 + m1 * r0;
    double m2 = goh / d1p, d2p = d2 - m2 * goh, r2p = r2 + m2 * r1p;
    temp[2] = r2p / d2p;
    temp[1] = (r1p + goh * temp[2]) / d1p;
    temp[0] = (r0 + geo * temp[1]) / d0;
    return ga * (temp[2] - t_amb) * h;
}

/* the network's capacities and conductances (net) from its parameters (par: the last six of CVT_PARAMETERS, oil
   volume [L], steel mass [kg], housing capacity [J/K], the three conductances [W/K]) and the design's properties
   (props: the last three of CVT_DESIGN, the oil's density [kg/m^3] and specific heat, the steel's [J/(kg K)]) */
static void network(const double par[6], const double props[3], double net[6]) {
    net[0] = par[1] * props[2];
    net[1] = par[0] * 1e-3 * props[0] * props[1];
    net[2] = par[2];
    net[3] = par[3]; net[4] = par[4]; net[5] = par[5];
}

void cvt_warm_up(const double *par, const double *props, int n, const double *dt, const double *qe, const double *qo,
                 double t_amb, double *temps, double *rejected, double *net_out) {
    double net[6];
    int k;
    network(par, props, net);
    memcpy(net_out, net, sizeof(net));
    for (k = 0; k < n; k++) {
        memcpy(temps + 3 * (k + 1), temps + 3 * k, 3 * sizeof(double));
        rejected[k] = warm_step(net, temps + 3 * (k + 1), qe[k], qo[k], t_amb, dt[k]);
    }
}

/* the heat stored in the network since the soak [J] (0 when it is held) */
static double stored_heat(const CvtModel *m, const double *s) {
    if (!m->warm_up) return 0.0;
    return m->net[0] * (s[ST_temp_elements] - m->fluid_temperature_C) + m->net[1] * (s[ST_temp_oil] - m->fluid_temperature_C)
           + m->net[2] * (s[ST_temp_housing] - m->fluid_temperature_C);
}

/* the heat balance: the losses minus the heat rejected minus the heat stored [J] (round-off only) */
static double heat_residual(const CvtModel *m, const double *s) {
    return s[ST_e_slip] + s[ST_e_spin] + s[ST_e_bearing] - s[ST_e_rejected] - stored_heat(m, s);
}

static double stored_energy(const CvtModel *m, const double *s) {
    return 0.5 * (m->j_in * s[ST_w_in] * s[ST_w_in] + m->n_rollers * m->j_roller * s[ST_w_roller] * s[ST_w_roller]
                  + m->j_idler * s[ST_w_idler] * s[ST_w_idler] + m->j_out * s[ST_w_out] * s[ST_w_out]
                  + m->shaft_k * s[ST_twist] * s[ST_twist]);
}

/* converged when every residual is below 1e-13 of its torque scale or within a small multiple of its
   round-off floor (the creep velocities are small differences of large surface speeds) */
static int converged(const double R[NX], const double scale[NX], const double noise[NX], double rel, double mult) {
    int a;
    for (a = 0; a < NX; a++)
        if (fabs(R[a]) > rel * scale[a] && fabs(R[a]) > mult * noise[a]) return 0;
    return 1;
}

/* one backward-Euler substep towards the commanded tilt `target`, in *st; returns 0 on success, with the forces at the
   accepted state in *st */
static int substep(const CvtModel *m, double *state, const double *in, double h, double target, Step *st,
                   char *msg, int len) {
    double x0[NX] = {state[ST_w_in], state[ST_w_roller], state[ST_w_idler], state[ST_w_out]}, x[NX], R[NX], Jac[NX][NX];
    double dx[NX], scale[NX], noise[NX], ts, res, N = m->n_rollers;
    int it, a, i;
    prepare(m, state, in, actuator(m, state[ST_tilt], target, h), h, st);
    memcpy(x, x0, sizeof(x));
    residual(m, st, x0, x, R, Jac, noise);
    /* torque scale: the input contact's limiting traction at its body radius, for all rollers */
    ts = N * st->tr[0].flim * fabs(st->geo[0][0]) + 1e-12;
    for (a = 0; a < NX; a++) scale[a] = ts;
    scale[1] = ts / N;
    res = scaled_norm(R, scale);
    /* Newton with a backtracking line search. It stops when the residuals are at round-off, or when the Newton
       step itself is at round-off (the residuals of coupled equations cannot all reach their own floor). */
    for (it = 0; it < 60 && !converged(R, scale, noise, 1e-13, 64.0); it++) {
        double lam = 1.0, trial[NX], Rt[NX], Jt[NX][NX], nt[NX], rt, step = 0.0;
        int tries;
        for (a = 0; a < NX; a++) R[a] = -R[a];
        if (solve(Jac, R, dx)) { snprintf(msg, len, "singular Jacobian at tilt %g", st->tilt); return 1; }
        for (a = 0; a < NX; a++) step = fmax(step, fabs(dx[a]) / (fabs(x[a]) + 1.0));
        for (tries = 0; ; tries++) {
            for (a = 0; a < NX; a++) trial[a] = x[a] + lam * dx[a];
            residual(m, st, x0, trial, Rt, Jt, nt);
            rt = scaled_norm(Rt, scale);
            if (rt < res * (1.0 - 1e-4 * lam) || step < 1e-12 || tries == 10) break;
            lam *= 0.5;
        }
        if (!isfinite(rt)) { snprintf(msg, len, "non-finite residual"); return 1; }
        if (rt >= res && step >= 1e-12) {  /* no descent: keep the present iterate */
            for (a = 0; a < NX; a++) R[a] = -R[a];
            residual(m, st, x0, x, R, Jac, noise);
            break;
        }
        memcpy(x, trial, sizeof(x)); memcpy(R, Rt, sizeof(R)); memcpy(Jac, Jt, sizeof(Jac)); memcpy(noise, nt, sizeof(nt));
        res = rt;
        if (step < 1e-12) break;
    }
    if (!converged(R, scale, noise, 1e-10, 1e3)) {
        snprintf(msg, len, "Newton did not converge (scaled residual %.3g)", sqrt(res));
        return 2;
    }
    /* st now holds the forces and bearing torques at the accepted state x */
    {
        /* energies: each equation times its mid-step speed, so that the balance is exact */
        double sig = m->out_sign, wrel = sig * x[3] - st->w_load, wrel_mid = 0.5 * (wrel + st->w_rel0);
        double twist = st->twist0 + h * wrel_mid, twist_mid = 0.5 * (twist + st->twist0);
        double t_shaft = m->shaft_k * twist_mid + m->shaft_d * wrel, mid[NX], slip = 0.0, spin = 0.0;
        for (a = 0; a < NX; a++) mid[a] = 0.5 * (x[a] + x0[a]);
        for (i = 0; i < m->ncontacts; i++) {
            double cm, sm;
            contact_state(m, st, mid, i, &cm, &sm);
            slip += N * st->tr[i].f * cm * h;
            spin += N * st->tr[i].m * sm * h;
        }
        state[ST_e_in] += st->torque_in * mid[0] * h;
        state[ST_e_out] += t_shaft * st->w_load * h;
        double bearing = (N * st->bearing_roller * mid[1] + st->bearing_idler * mid[2]) * h;
        state[ST_e_slip] += slip;
        state[ST_e_spin] += spin;
        state[ST_e_bearing] += bearing;
        /* the losses heat the network (the contacts' the rolling elements, the bearings' the oil), or, held, leave */
        if (m->warm_up) {
            double temp[3] = {state[ST_temp_elements], state[ST_temp_oil], state[ST_temp_housing]};
            state[ST_e_rejected] += warm_step(m->net, temp, (slip + spin) / h, bearing / h, in[IN_ambient_temperature_C], h);
            state[ST_temp_elements] = temp[0]; state[ST_temp_oil] = temp[1]; state[ST_temp_housing] = temp[2];
        } else {
            state[ST_e_rejected] += slip + spin + bearing;
        }
        state[ST_e_damping] += m->shaft_d * wrel * wrel_mid * h;
        state[ST_w_in] = x[0]; state[ST_w_roller] = x[1]; state[ST_w_idler] = x[2]; state[ST_w_out] = x[3];
        state[ST_twist] = twist;
        state[ST_tilt] = st->tilt;
    }
    return 0;
}

/* the traction safety factor of contact i at the speeds x (st: the forces there): the largest traction up to the
   creep limit (same spin, film) over the present one, at the limit (the isothermal traction rises with the creep)
   or the peak of the heated curve from the present creep to the limit (peak_traction; cvt_fmu/steady.py refines
   it); 1e300 for a contact without traction. bound_only: a heated contact within the limit answers 1 without its
   scan (its factor is at least 1: the scan starts at its own traction) */
static double contact_safety(const CvtModel *m, Step *st, const double *x, int i, int bound_only) {
    const Contact *c = &m->contact[i];
    double f = fabs(st->tr[i].f), sgn = st->tr[i].f > 0 ? 1.0 : -1.0, best;
    double lim = m->max_creep * fabs(c->body == 0 ? x[body_index(c->body)] * st->geo[i][0] : x[1] * st->geo[i][1]);
    if (!(f > 1e-9 * st->tr[i].flim && lim > 0.0)) return 1e300;
    if (c->thermal) {
        /* from the present creep (its traction known) or, beyond the limit, from the limit */
        int within = fabs(st->c[i]) <= lim && (st->c[i] > 0) == (sgn > 0);
        if (within && bound_only) return 1.0;
        best = peak_traction(c, &st->nodes[i], within ? st->c[i] : sgn * fmin(fabs(st->c[i]), lim), within ? f : -1.0,
                             sgn * lim, st->s[i]);
    } else {
        Traction cap;
        traction(c, &st->nodes[i], sgn * lim, st->s[i], &cap);
        best = fabs(cap.f);
    }
    return best / f;
}

/* the outputs a step may leave until they are read (CVT_DEFERRED, cvt_kernel.h): the traction safety factor and
   reserve, the film temperatures */
static void deferred_outputs(const CvtModel *m, Step *st, const double *state, double *out) {
    double x[NX] = {state[ST_w_in], state[ST_w_roller], state[ST_w_idler], state[ST_w_out]}, sf = 1e300, temps[3][2];
    int i, k;
    for (i = 0; i < 3; i++) temps[i][0] = temps[i][1] = state[ST_temp_elements];  /* no contact: the bulk */
    for (i = 0; i < m->ncontacts; i++) {
        double rise[2], ratio = contact_safety(m, st, x, i, 0);
        film_rise(&m->contact[i], &st->nodes[i], st->c[i], st->s[i], rise);
        for (k = 0; k < 2; k++) temps[m->contact[i].body][k] = st->bulk + rise[k];
        if (ratio < sf) sf = ratio;
    }
    out[OUT_traction_safety_factor] = sf < 1e300 ? sf : 1e6;
    out[OUT_traction_reserve] = 1.0 - 1.0 / out[OUT_traction_safety_factor];
    out[OUT_film_temperature_input_max_C] = temps[0][0]; out[OUT_film_temperature_input_mean_C] = temps[0][1];
    out[OUT_film_temperature_output_max_C] = temps[1][0]; out[OUT_film_temperature_output_mean_C] = temps[1][1];
    out[OUT_film_temperature_idler_max_C] = temps[2][0]; out[OUT_film_temperature_idler_mean_C] = temps[2][1];
}

/* outputs at the present state: the forces of the last substep (at its accepted state, the film of its start,
   in *st), or evaluated there when no substep was taken (have 0); the deferred ones (CVT_DEFERRED) too unless
   `defer` (then only when gross slip begins: its notice names the safety factor) */
static int outputs(const CvtModel *m, const double *state, const double *in, int saturated, Step *st, int have,
                   double *out, int defer) {
    double x[NX] = {state[ST_w_in], state[ST_w_roller], state[ST_w_idler], state[ST_w_out]}, R[NX], Jac[NX][NX];
    double N = m->n_rollers, p_slip = 0, p_spin = 0, p_bear, sf_rolling = 1e300, pmax = 0, tt, noise[NX];
    double creeps[3] = {0, 0, 0}, sig = m->out_sign, ratio, ideal, p_in, absorbed, eff, p_ci = 0, p_co = 0;
    int i, k;
    if (!have) {
        prepare(m, state, in, state[ST_tilt], 1.0, st);
        residual(m, st, x, x, R, Jac, noise);  /* x0 = x: only the forces */
    }
    for (i = 0; i < m->ncontacts; i++) {
        const Contact *c = &m->contact[i];
        const double *g = st->geo[i];
        double vb = x[body_index(c->body)] * g[0], vr = x[1] * g[1];
        double body_power = N * (st->tr[i].f * g[0] + st->tr[i].m * g[2]) * x[body_index(c->body)];
        p_slip += N * st->tr[i].f * st->c[i];
        p_spin += N * st->tr[i].m * st->s[i];
        /* power the contacts take from the input disc and give to the output disc (no inertia terms) */
        if (c->body == 0) p_ci += body_power;
        if (c->body == 1) p_co -= body_power;
        if (st->tr[i].pmax > pmax) pmax = st->tr[i].pmax;
        /* creep coefficient as in the papers: (driving - driven) / driving surface speed */
        if (c->body == 0) creeps[0] = fabs(vb) > 1e-9 ? 1.0 - fabs(vr) / fabs(vb) : 0.0;
        else creeps[c->body] = fabs(vr) > 1e-9 ? 1.0 - fabs(vb) / fabs(vr) : 0.0;
        if (st->u[i] > SLIP_MIN_ROLLING) {  /* gross slip: a rolling contact beyond its capacity */
            double safety = contact_safety(m, st, x, i, 1);
            if (safety < sf_rolling) sf_rolling = safety;
        }
    }
    p_bear = N * st->bearing_roller * x[1] + st->bearing_idler * x[2];
    ideal = ideal_ratio_at(m, st->tilt);
    ratio = fabs(x[0]) > 1e-9 ? sig * x[3] / x[0] : ideal;
    p_in = in[IN_input_torque_Nm] * x[0];
    /* efficiency of the variator: delivered over absorbed power of the contacts (Carbone eq 25, planetary eq 35);
       in steady state the contacts' input power is the shaft's; in gross slip it falls with the power ratio */
    absorbed = (p_ci > 0 ? p_ci : 0) + (p_co < 0 ? -p_co : 0);
    eff = absorbed > 0 ? ((p_co > 0 ? p_co : 0) + (p_ci < 0 ? -p_ci : 0)) / absorbed : 0.0;
    out[OUT_input_speed_rad_s] = x[0];
    out[OUT_output_torque_Nm] = m->shaft_k * state[ST_twist] + m->shaft_d * (sig * x[3] - in[IN_load_speed_rad_s]);
    out[OUT_output_speed_rad_s] = sig * x[3];
    out[OUT_roller_speed_rad_s] = x[1];
    out[OUT_idler_speed_rad_s] = x[2];
    out[OUT_actual_ratio] = ratio;
    out[OUT_ideal_ratio] = ideal;
    out[OUT_tilt_angle_rad] = st->tilt;
    out[OUT_efficiency] = eff;
    out[OUT_speed_efficiency] = ideal > 0 && ratio > 0 ? (p_ci >= 0 ? ratio / ideal : ideal / ratio) : 0.0;
    out[OUT_torque_efficiency] = out[OUT_speed_efficiency] > 0 ? eff / out[OUT_speed_efficiency] : 0.0;
    out[OUT_loss_slip_W] = p_slip; out[OUT_loss_spin_W] = p_spin; out[OUT_loss_bearing_W] = p_bear;
    out[OUT_creep_input] = creeps[0]; out[OUT_creep_output] = creeps[1]; out[OUT_creep_idler] = creeps[2];
    out[OUT_max_pressure_Pa] = pmax;
    out[OUT_contact_normal_force_N] = st->fn;
    k = locate(st->tilt, m->g0, m->dg, m->ng, &tt);
    out[OUT_clamping_force_N] = st->fn * (m->clamping_factor[k] * (1 - tt) + m->clamping_factor[k + 1] * tt);
    out[OUT_ratio_command_saturated] = saturated;
    out[OUT_energy_input_J] = state[ST_e_in]; out[OUT_energy_output_J] = state[ST_e_out];
    out[OUT_energy_slip_J] = state[ST_e_slip]; out[OUT_energy_spin_J] = state[ST_e_spin];
    out[OUT_energy_bearing_J] = state[ST_e_bearing]; out[OUT_energy_shaft_damping_J] = state[ST_e_damping];
    out[OUT_energy_elastic_J] = 0.5 * m->shaft_k * state[ST_twist] * state[ST_twist];
    out[OUT_energy_kinetic_J] = stored_energy(m, state) - out[OUT_energy_elastic_J];
    out[OUT_energy_balance_residual_J] = state[ST_e_in] - state[ST_e_out] - state[ST_e_slip] - state[ST_e_spin]
                                         - state[ST_e_bearing] - state[ST_e_damping]
                                         - (stored_energy(m, state) - state[ST_e_stored0]);
    out[OUT_input_power_W] = p_in;
    out[OUT_output_power_W] = out[OUT_output_torque_Nm] * in[IN_load_speed_rad_s];
    out[OUT_gross_slip] = sf_rolling < 1.0 ? 1.0 : 0.0;  /* rolling contacts only: at standstill sf means nothing */
    out[OUT_normal_force_limited] = st->fn_limited;
    out[OUT_rolling_elements_temperature_C] = state[ST_temp_elements];
    out[OUT_oil_temperature_C] = state[ST_temp_oil];
    out[OUT_housing_temperature_C] = state[ST_temp_housing];
    out[OUT_heat_to_ambient_W] = m->warm_up ? m->net[5] * (state[ST_temp_housing] - in[IN_ambient_temperature_C])
                                            : p_slip + p_spin + p_bear;
    out[OUT_energy_heat_rejected_J] = state[ST_e_rejected];
    out[OUT_heat_stored_J] = stored_heat(m, state);
    out[OUT_heat_balance_residual_J] = heat_residual(m, state);
    out[OUT_bulk_temperature_clamped] = st->bulk_clamped;
    if (defer && !out[OUT_gross_slip]) return 1;
    deferred_outputs(m, st, state, out);
    return 0;
}

/* a state the integration may end in: finite, speeds within MAX_SPEED, the energy audit at round-off */
static int credible(const CvtModel *m, const double *s, char *msg, int len) {
    double scale = 1.0, res;
    int k;
    for (k = 0; k < CVT_N_STATE; k++)
        if (!isfinite(s[k])) { snprintf(msg, len, "the step result is not finite (state %s)", cvt_layout(CVT_LAYOUT_STATE, k)); return 0; }
    for (k = ST_w_in; k <= ST_w_out; k++)
        if (fabs(s[k]) > MAX_SPEED) {
            snprintf(msg, len, "the step would take %s to %g rad/s, beyond the credible %g rad/s",
                     cvt_layout(CVT_LAYOUT_STATE, k), s[k], MAX_SPEED);
            return 0;
        }
    for (k = ST_e_in; k <= ST_e_damping; k++) scale += fabs(s[k]);
    scale += stored_energy(m, s) + fabs(s[ST_e_stored0]);
    res = s[ST_e_in] - s[ST_e_out] - s[ST_e_slip] - s[ST_e_spin] - s[ST_e_bearing] - s[ST_e_damping]
          - (stored_energy(m, s) - s[ST_e_stored0]);
    if (fabs(res) > 1e-6 * scale) {
        snprintf(msg, len, "the step would break the energy balance (residual %.3g J of %.3g J)", res, scale);
        return 0;
    }
    res = heat_residual(m, s);
    if (fabs(res) > 1e-6 * scale) {
        snprintf(msg, len, "the step would break the heat balance (residual %.3g J of %.3g J)", res, scale);
        return 0;
    }
    return 1;
}

/* advance by dt (0: only the outputs); returns 0, or an error code with a message (the state is then unchanged) */
int cvt_step(const CvtModel *m, double *state, const double *in, double dt, double *out, CvtStep *last, char *msg,
             int len) {
    int n, k, saturated = 0, rc, budget, have;
    double entry[CVT_N_STATE], target;
    CvtStep own, *w = last != NULL ? last : &own;
    Step *work;
    if (last == NULL) cvt_step_reset(&own);
    work = &w->st[1 - w->current];  /* the substeps' (the last step's stays for its deferred outputs) */
    msg[0] = 0;
    memcpy(entry, state, sizeof(entry));
    for (k = 0; k < CVT_N_INPUT; k++)
        if (!isfinite(in[k])) {
            snprintf(msg, len, "input %s = %g is not finite", cvt_layout(CVT_LAYOUT_INPUT, k), in[k]);
            return 10;
        }
    if (m->clamp_mode == 2 && in[IN_normal_force_command_N] <= 0.0) {
        snprintf(msg, len, "input normal_force_command_N = %g N must be positive (external clamping)",
                 in[IN_normal_force_command_N]);
        return 11;
    }
    if (!(dt >= 0.0) || !isfinite(dt)) { snprintf(msg, len, "communication step %g s is invalid", dt); return 12; }
    if (dt > MAX_SUBSTEPS * m->max_step) {
        snprintf(msg, len, "communication step %g s needs more than %d internal steps of %g s; take shorter steps",
                 dt, MAX_SUBSTEPS, m->max_step);
        return 12;
    }
    target = tilt_for_ratio(m, in[IN_ratio_command], &saturated);
    n = dt > 0.0 ? (int)ceil(dt / m->max_step - 1e-9) : 0;
    if (dt > 0.0 && n < 1) n = 1;
    budget = 64 * n + 1000;  /* substep attempts, so that repeated halving cannot hang the host */
    have = 0;
    for (k = 0; k < n; k++) {
        /* a substep whose Newton iteration fails is retried as two half steps, recursively; after a success the
           substep grows back */
        double save[CVT_N_STATE], full = dt / n, remaining = full, sub = full;
        int halvings = 0;
        while (remaining > 0.0) {
            if (sub > remaining) sub = remaining;
            memcpy(save, state, sizeof(save));
            rc = --budget < 0 ? 3 : substep(m, state, in, sub, target, work, msg, len);
            if (rc == 3) snprintf(msg, len, "too many failed internal steps");
            if (rc != 0) {
                memcpy(state, save, sizeof(save));
                if (rc == 3 || ++halvings > 20) { memcpy(state, entry, sizeof(entry)); return rc; }
                sub *= 0.5;
                continue;
            }
            have = 1;
            remaining -= sub;
            if (remaining < 1e-14 * dt) remaining = 0.0;
            if (sub < full) sub *= 2.0;
        }
    }
    if (!credible(m, state, msg, len)) { memcpy(state, entry, sizeof(entry)); return 13; }
    w->current = 1 - w->current;
    w->pending = outputs(m, state, in, saturated, work, have, out, last != NULL);
    if (w->pending) memcpy(w->state, state, sizeof(w->state));
    return 0;
}

size_t cvt_step_size(void) { return sizeof(CvtStep); }

int cvt_deferred(const CvtModel *m, CvtStep *last, double *outputs) {
    if (!last->pending) return 0;
    deferred_outputs(m, &last->st[last->current], last->state, outputs);
    last->pending = 0;
    return 1;
}

void cvt_step_reset(CvtStep *last) {
    last->current = 0;
    last->pending = 0;
}

int cvt_notice(const double *before, const double *after, const double *in, char *msg, int len) {
    int slip = after[OUT_gross_slip] != 0.0 && before[OUT_gross_slip] == 0.0;
    int limited = after[OUT_normal_force_limited] != 0.0 && before[OUT_normal_force_limited] == 0.0;
    if (after[OUT_bulk_temperature_clamped] != 0.0 && before[OUT_bulk_temperature_clamped] == 0.0) {
        snprintf(msg, len, "the contacts' bulk temperature %.1f degC left the range of the contact tables: held at its "
                 "edge", after[OUT_rolling_elements_temperature_C]);
        return 1;
    }
    if (!slip && !limited) return 0;
    snprintf(msg, len, "%s%s%s", slip ? "gross slip: the demand exceeds the traction capacity" : "",
             slip && limited ? "; " : "", limited ? "the normal force was limited to the range of the contact tables" : "");
    if (slip) {
        size_t n = strlen(msg);
        snprintf(msg + n, len - n, " (traction safety factor %.3f < 1 at input torque %g N m)",
                 after[OUT_traction_safety_factor], in[IN_input_torque_Nm]);
    }
    if (limited) {
        size_t n = strlen(msg);
        snprintf(msg + n, len - n, " (normal force %g N)", after[OUT_contact_normal_force_N]);
    }
    return 1;
}

double cvt_tilt_for_ratio(const CvtModel *m, double ratio) {
    int saturated;
    return tilt_for_ratio(m, ratio, &saturated);
}

/* consistent initial state at rest or rolling without creep: speeds from the input speed and the tilt */
void cvt_initial_state(const CvtModel *m, double *state, double w_in, double ideal_ratio) {
    int i, k, saturated;
    double t, geo[4], wr, tilt = tilt_for_ratio(m, ideal_ratio, &saturated);
    memset(state, 0, sizeof(double) * CVT_N_STATE);
    k = locate(tilt, m->g0, m->dg, m->ng, &t);
    for (i = 0; i < 4; i++) geo[i] = lerp_row(m->contact[0].geometry, 4, k, t, i);
    wr = w_in * geo[0] / geo[1];
    state[ST_w_in] = w_in;
    state[ST_w_roller] = wr;
    for (i = 1; i < m->ncontacts; i++) {
        double g0 = lerp_row(m->contact[i].geometry, 4, k, t, 0), g1 = lerp_row(m->contact[i].geometry, 4, k, t, 1);
        state[m->contact[i].body == 1 ? ST_w_out : ST_w_idler] = wr * g1 / g0;
    }
    state[ST_tilt] = tilt;
    state[ST_e_stored0] = stored_energy(m, state);
    /* soaked: every node of the network at the fluid's temperature */
    state[ST_temp_elements] = state[ST_temp_oil] = state[ST_temp_housing] = m->fluid_temperature_C;
}

/* ---------------------------------------------------------------- building the model */
static const double *block(const CvtbFile *f, const char *name, size_t want, char *msg, int len) {
    size_t n;
    const double *p = (const double *)cvtb_find(f, name, CVTB_FLOAT64, &n);
    if (p == NULL) { snprintf(msg, len, "contact tables have no block %s", name); return NULL; }
    if (n != want) { snprintf(msg, len, "contact tables block %s has %lu values, expected %lu", name, (unsigned long)n,
                              (unsigned long)want); return NULL; }
    return p;
}

static int whole(double v, int lo, int hi) { return isfinite(v) && v == floor(v) && v >= lo && v <= hi; }

static int set_parameters(CvtModel *m, const double *d, const double *p, char *msg, int len) {
    int k, geo = p[PAR_inertias_from_geometry] != 0.0;
    for (k = 0; k < CVT_N_PARAMETER; k++)
        if (!isfinite(p[k])) {
            snprintf(msg, len, "parameter %s = %g is not finite", cvt_layout(CVT_LAYOUT_PARAMETER, k), p[k]);
            return 2;
        }
    m->j_in = (geo ? d[DES_j_input_geometry] : p[PAR_input_disc_inertia_kg_m2]) + p[PAR_lumped_input_inertia_kg_m2];
    m->j_roller = geo ? d[DES_j_roller_geometry] : p[PAR_roller_inertia_kg_m2];
    m->j_idler = geo ? d[DES_j_idler_geometry] : p[PAR_idler_inertia_kg_m2];
    m->j_out = geo ? d[DES_j_output_geometry] : p[PAR_output_disc_inertia_kg_m2];
    m->shaft_k = p[PAR_shaft_stiffness_Nm_per_rad];
    m->shaft_d = p[PAR_shaft_damping_Nms_per_rad];
    m->act_tau = p[PAR_actuator_time_constant_s];
    m->act_rate = p[PAR_actuator_rate_limit_rad_s];
    m->fn_preload = p[PAR_cam_preload_N];
    m->fn_gain = p[PAR_cam_gain_N_per_Nm];
    m->film_min = p[PAR_min_film_thickness_m];
    m->max_step = p[PAR_max_internal_step_s];
    m->max_creep = p[PAR_max_creep];
    m->w_eps = p[PAR_bearing_smoothing_speed_rad_s];
    network(p + PAR_oil_volume_L, d + DES_oil_density_kg_m3, m->net);
    if (m->warm_up && !(m->net[0] > 0 && m->net[1] > 0 && m->net[2] > 0 && m->net[3] > 0 && m->net[4] > 0
                        && m->net[5] >= 0)) {
        snprintf(msg, len, "the warm-up needs positive heat capacities and conductances (the ambient's may be 0)");
        return 2;
    }
    /* what would divide by zero or integrate backwards (the physical ranges are the schema's) */
    if (!(m->j_in > 0 && m->j_roller > 0 && m->j_out > 0 && m->j_idler >= 0 && p[PAR_lumped_input_inertia_kg_m2] >= 0
          && (m->ncontacts < 3 || m->j_idler > 0))) { snprintf(msg, len, "the inertias must be positive"); return 2; }
    if (!(m->shaft_k > 0 && m->shaft_d >= 0 && m->act_tau >= 0 && m->act_rate > 0 && m->fn_preload >= 0
          && m->fn_gain >= 0 && m->film_min > 0 && m->max_step >= 1e-6 && m->max_step <= 0.1 && m->max_creep > 0
          && m->max_creep <= 0.5 && m->w_eps > 0)) {
        snprintf(msg, len, "a parameter is outside the range the kernel can integrate (see the FMU's documentation)");
        return 2;
    }
    return 0;
}

/* the capacity table of clamping mode 3: sizes, increasing tilts and forces, finite positive capacities */
static int capacity_table(CvtModel *m, const double *c, size_t n, char *msg, int len) {
    size_t i, nt, nf;
    if (c == NULL || n < 2 || !whole(c[0], 2, 1000) || !whole(c[1], 2, 1000)
        || n != 2 + (size_t)c[0] + (size_t)c[1] + 2 * (size_t)c[0] * (size_t)c[1]) {
        snprintf(msg, len, "clamping_mode 3 needs the design's capacity table (absent or malformed)");
        return 1;
    }
    nt = (size_t)c[0];
    nf = (size_t)c[1];
    for (i = 2; i < n; i++)
        if (!isfinite(c[i])) { snprintf(msg, len, "the capacity table holds a non-finite value"); return 1; }
    for (i = 1; i < nt; i++)
        if (!(c[2 + i] > c[1 + i])) { snprintf(msg, len, "the capacity table's tilts must increase"); return 1; }
    for (i = 0; i < nf; i++)
        if (!(c[2 + nt + i] > (i ? c[1 + nt + i] : 0.0))) {
            snprintf(msg, len, "the capacity table's forces must be positive and increase");
            return 1;
        }
    for (i = 2 + nt + nf; i < n; i++)  /* positive, and rising with the force at every tilt */
        if (!(c[i] > 0.0) || ((i - 2 - nt - nf) % nf != 0 && !(c[i] > c[i - 1]))) {
            snprintf(msg, len, "the capacity table's capacities must be positive and rise with the force");
            return 1;
        }
    m->cl_nt = (int)nt;
    m->cl_nf = (int)nf;
    m->cl_tilt = c + 2;
    m->cl_force = c + 2 + nt;
    m->cl_fwd = c + 2 + nt + nf;
    m->cl_rev = c + 2 + nt + nf + nt * nf;
    return 0;
}

int cvt_model_init(CvtModel *m, const void *tables, size_t size, const double *d, const double *parameters,
                   const double *clamping, size_t n_clamping, char *msg, int len) {
    CvtbFile f;
    const double *tilts, *grid;
    size_t ng;
    int i, nr, nw, ns, thermal;
    char name[40], err[200];
    memset(m, 0, sizeof(*m));
    /* the checksum is the caller's, once per buffer (cvt_kernel.h) */
    if (cvtb_open(&f, tables, size, 0, err, sizeof(err)) != 0) { snprintf(msg, len, "contact tables: %s", err); return 1; }
    if ((grid = block(&f, "tables.grid", CVT_N_GRID, msg, len)) == NULL) return 1;
    {   /* the grid's names must be this kernel's, in its order */
        size_t n;
        const char *names = (const char *)cvtb_find(&f, "tables.grid_names", CVTB_BYTES, &n);
        if (!cvt_layout_matches(CVT_LAYOUT_GRID, names, n)) {
            snprintf(msg, len, "the tables' grid layout does not match this kernel (tables written by another version)");
            return 1;
        }
    }
    for (i = 0; i < CVT_N_DESIGN; i++)
        if (!isfinite(d[i])) { snprintf(msg, len, "design scalar %s is not finite", cvt_layout(CVT_LAYOUT_DESIGN, i)); return 1; }
    for (i = 0; i < CVT_N_GRID; i++)
        if (!isfinite(grid[i])) { snprintf(msg, len, "table grid value %s is not finite", cvt_layout(CVT_LAYOUT_GRID, i)); return 1; }
    if (!whole(grid[GRID_ncontacts], 2, MAXC) || !whole(grid[GRID_log_rho_nodes], 2, 10000)
        || !whole(grid[GRID_beta_nodes], 2, 10000) || !(grid[GRID_log_rho_step] > 0) || !(grid[GRID_beta_step] > 0)
        || !whole(grid[GRID_thermal], 0, 1) || !whole(grid[GRID_speed_nodes], 1, 1000) || !(grid[GRID_log_speed_step] > 0)
        || (grid[GRID_thermal] != 0.0) != (grid[GRID_speed_nodes] > 1) || !whole(grid[GRID_temperature_nodes], 1, 100)
        || !(grid[GRID_temperature_step_C] > 0)) {
        snprintf(msg, len, "the tables' grid is out of range");
        return 1;
    }
    if (!whole(d[DES_clamp_mode], 0, 3) || !whole(d[DES_roller_bearing_kind], 0, 1) || !(d[DES_n_rollers] >= 1)
        || !(d[DES_normal_force_min_N] > 0) || !(d[DES_normal_force_max_N] >= d[DES_normal_force_min_N])
        || !(d[DES_normal_force_N] > 0) || !whole(d[DES_warm_up], 0, 1)) {
        snprintf(msg, len, "design scalars out of range");
        return 1;
    }
    tilts = (const double *)cvtb_find(&f, "geometry.tilts", CVTB_FLOAT64, &ng);
    if (tilts == NULL || ng < 2 || ng > 1000000 || !(tilts[1] > tilts[0])) {
        snprintf(msg, len, "contact tables have no valid geometry.tilts block");
        return 1;
    }
    m->ng = (int)ng;
    m->g0 = tilts[0];
    m->dg = tilts[1] - tilts[0];
    if ((m->ideal_ratio = block(&f, "geometry.ideal_ratio", ng, msg, len)) == NULL) return 1;
    if ((m->clamping_factor = block(&f, "geometry.clamping_factor", ng, msg, len)) == NULL) return 1;
    for (i = 1; i < m->ng; i++)
        if (!(m->ideal_ratio[i] > m->ideal_ratio[i - 1])) { snprintf(msg, len, "the ideal ratios of the tables do not increase"); return 1; }
    m->ncontacts = (int)grid[GRID_ncontacts];
    nr = (int)grid[GRID_log_rho_nodes];
    nw = (int)grid[GRID_beta_nodes];
    ns = (int)grid[GRID_speed_nodes];
    thermal = grid[GRID_thermal] != 0.0;
    m->nt = (int)grid[GRID_temperature_nodes];
    m->t0 = grid[GRID_temperature_min_C];
    m->dtemp = grid[GRID_temperature_step_C];
    m->fluid_temperature_C = d[DES_fluid_temperature_C];
    m->warm_up = (int)d[DES_warm_up];
    if ((m->log_viscosity = block(&f, "tables.log_viscosity", (size_t)m->nt, msg, len)) == NULL) return 1;
    if (m->warm_up && m->nt < 2) {
        snprintf(msg, len, "a CVT that warms up needs contact tables over the bulk temperature (these have one node)");
        return 1;
    }
    if (m->nt > 1 && !(m->fluid_temperature_C >= m->t0 - 1e-9 && m->fluid_temperature_C <= m->t0 + m->dtemp * (m->nt - 1) + 1e-9)) {
        snprintf(msg, len, "the soak temperature %g degC lies outside the contact tables' [%g, %g] degC",
                 m->fluid_temperature_C, m->t0, m->t0 + m->dtemp * (m->nt - 1));
        return 1;
    }
    for (i = 0; i < m->nt; i++)
        if (!isfinite(m->log_viscosity[i])) { snprintf(msg, len, "tables.log_viscosity is not finite"); return 1; }
    m->log_viscosity_soak = log_viscosity_at(m, m->fluid_temperature_C);
    for (i = 0; i < m->ncontacts; i++) {
        Contact *c = &m->contact[i];
        const double *info;
        size_t nkl, j;
        snprintf(name, sizeof(name), "contact%d.info", i);
        if ((info = block(&f, name, 4, msg, len)) == NULL) return 1;
        if (!whole(info[0], 0, 2) || !whole(info[2], 1, 1000) || !whole(info[3], 1, 1000) || !(info[1] > 0)) {
            snprintf(msg, len, "contact tables block %s is out of range", name);
            return 1;
        }
        c->body = (int)info[0];
        c->load_share = info[1];
        c->nk = (int)info[2];
        c->nl = (int)info[3];
        c->nr = nr;
        c->nw = nw;
        c->lr0 = grid[GRID_log_rho_min];
        c->dlr = grid[GRID_log_rho_step];
        c->dbeta = grid[GRID_beta_step];
        c->ns = ns;
        c->thermal = thermal;
        c->lu0 = grid[GRID_log_speed_min];
        c->u_min = pow(10.0, c->lu0);
        c->dlu = grid[GRID_log_speed_step];
        c->nt = m->nt;
        c->t0 = m->t0;
        c->dtemp = m->dtemp;
        nkl = (size_t)m->nt * c->nk * c->nl * ns;  /* the tables' sources: temperatures x Hertz nodes x speeds */
        snprintf(name, sizeof(name), "contact%d.tilts", i);
        if ((c->tilts = block(&f, name, c->nk, msg, len)) == NULL) return 1;
        snprintf(name, sizeof(name), "contact%d.log_loads", i);
        if ((c->log_loads = block(&f, name, c->nl, msg, len)) == NULL) return 1;
        snprintf(name, sizeof(name), "contact%d.log_scalars", i);
        if ((c->log_scalars = block(&f, name, nkl / ns * 5, msg, len)) == NULL) return 1;
        for (j = 0; j < nkl / ns * 5; j++)
            if (!isfinite(c->log_scalars[j])) {  /* ln of positive values */
                snprintf(msg, len, "%s: entry %u is %g, not finite", name, (unsigned)j, c->log_scalars[j]);
                return 1;
            }
        snprintf(name, sizeof(name), "contact%d.newtonian", i);
        if ((c->newtonian = block(&f, name, nkl * 2, msg, len)) == NULL) return 1;
        c->per_table = 2 * (size_t)nr * nw * 8;
        c->per_rise = 2 * (size_t)nr * nw * 2;
        snprintf(name, sizeof(name), "contact%d.table", i);
        if ((c->table = block(&f, name, nkl * c->per_table, msg, len)) == NULL) return 1;
        if (thermal) {
            snprintf(name, sizeof(name), "contact%d.temperature", i);
            if ((c->temperature = block(&f, name, nkl * c->per_rise, msg, len)) == NULL) return 1;
        }
        snprintf(name, sizeof(name), "contact%d.geometry", i);
        if ((c->geometry = block(&f, name, ng * 4, msg, len)) == NULL) return 1;
    }
    if (m->contact[0].body != 0 || m->contact[m->ncontacts - 1].body != 1) {
        snprintf(msg, len, "the tables' contacts must run from the input to the output");
        return 1;
    }
    m->n_rollers = d[DES_n_rollers];
    m->out_sign = d[DES_out_sign];
    m->film_exponent = grid[GRID_film_exponent];
    m->roller_bearing_kind = (int)d[DES_roller_bearing_kind];
    m->rb_c0 = d[DES_rb_c0]; m->rb_x = d[DES_rb_x]; m->rb_b = d[DES_rb_b]; m->rb_c1 = d[DES_rb_c1];
    m->ib_c0 = d[DES_ib_c0]; m->ib_x = d[DES_ib_x]; m->ib_b = d[DES_ib_b];
    m->clamp_mode = (int)d[DES_clamp_mode];
    m->fn_const = d[DES_normal_force_N];
    m->fn_min = d[DES_normal_force_min_N];
    m->fn_max = d[DES_normal_force_max_N];
    m->clamp_sf = d[DES_clamp_safety_factor];
    if (m->clamp_mode == 3 && capacity_table(m, clamping, n_clamping, msg, len) != 0) return 1;
    return set_parameters(m, d, parameters, msg, len);
}

/* the interpolated traction of contact i (for tests): out = F, M, dF/dc, dF/ds, dM/dc, dM/ds, p_max, F_lim, and the
   film's max and mean temperature rise */
void cvt_contact_traction(const CvtModel *m, int i, double tilt, double fn, double u, double temp, double cv, double s,
                          double *out) {
    Traction t;
    Nodes nd;
    locate_contact(&m->contact[i], tilt, log10(fn), u, pow(u, m->film_exponent), m->film_min, temp, &nd);
    traction(&m->contact[i], &nd, cv, s, &t);
    out[0] = t.f; out[1] = t.m; out[2] = t.fc; out[3] = t.fs; out[4] = t.mc; out[5] = t.ms; out[6] = t.pmax; out[7] = t.flim;
    film_rise(&m->contact[i], &nd, cv, s, out + 8);
}
