/*
 * plant_sim.c -- the host build's plant: a test double so the C device has angles to report.
 *
 * Two damped pendulums, the lower one driven: J1 phi'' = K u - b1 phi' - c1 sin(phi) - b2 (phi' - psi'),
 * J2 psi'' = -b2 (psi' - phi') - c2 sin(psi) (phi from hanging, psi absolute, delta = psi - phi,
 * u [V]). It is NOT the course's rig model (that is the Python reference rig behind the emulator):
 * its only job is to move plausibly -- a volt tilts the lower link by a few hundredths of a radian
 * within tens of milliseconds, upright is an (unstable) rest -- so that the protocol, the angle
 * limit and the controller can be exercised. The numbers below are illustrative, chosen for that.
 */
#include "plant_sim.h"

#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define J1 2.0e-3      /* [kg m^2] lower link about D1 */
#define J2 1.0e-3      /* [kg m^2] upper link about D2 */
#define KU 0.02        /* [N m / V] motor torque per amplifier volt */
#define B1 2.0e-3      /* [N m s] viscous friction at D1 */
#define B2 1.0e-4      /* [N m s] viscous friction at D2 */
#define C1 0.1         /* [N m] gravity torque scale, lower link */
#define C2 0.03        /* [N m] gravity torque scale, upper link */
#define R_MOTOR 2.0    /* [ohm] current = u / R (the test double has no inductance) */
#define DT_MAX 1.0e-4  /* [s] largest integration step */

static void deriv(const double *x, double u, double *dx)
{
    double rel = x[1] - x[3];
    dx[0] = x[1];
    dx[1] = (KU * u - B1 * x[1] - C1 * sin(x[0]) - B2 * rel) / J1;
    dx[2] = x[3];
    dx[3] = (B2 * rel - C2 * sin(x[2])) / J2;
}

static void rk4(plant_sim *p, double h)
{
    double x[4] = {p->phi, p->dphi, p->psi, p->dpsi}, k1[4], k2[4], k3[4], k4[4], y[4];
    int i;
    deriv(x, p->u, k1);
    for (i = 0; i < 4; i++) y[i] = x[i] + 0.5 * h * k1[i];
    deriv(y, p->u, k2);
    for (i = 0; i < 4; i++) y[i] = x[i] + 0.5 * h * k2[i];
    deriv(y, p->u, k3);
    for (i = 0; i < 4; i++) y[i] = x[i] + h * k3[i];
    deriv(y, p->u, k4);
    for (i = 0; i < 4; i++) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    p->phi = x[0]; p->dphi = x[1]; p->psi = x[2]; p->dpsi = x[3];
}

static void sim_read(void *ctx, int32_t *phi, int32_t *delta)
{
    plant_sim *p = ctx;
    *phi = (int32_t)lround(p->phi / p->res);
    *delta = (int32_t)lround((p->psi - p->phi) / p->res);
}

static float sim_apply(void *ctx, float u)
{
    plant_sim *p = ctx;
    int n = (int)ceil(p->ts / DT_MAX), i;
    float current = (float)(u / R_MOTOR);
    p->u = u;
    for (i = 0; i < n; i++)
        rk4(p, p->ts / n);
    return current;
}

static void sim_off(void *ctx) { ((plant_sim *)ctx)->u = 0.0; }

static void sim_place(void *ctx, int eq)
{
    static const double phi[4] = {0.0, M_PI, 0.0, M_PI}, delta[4] = {0.0, 0.0, M_PI, M_PI};
    plant_sim *p = ctx;
    p->phi = phi[eq];
    p->psi = phi[eq] + delta[eq];
    p->dphi = p->dpsi = 0.0;
}

static void sim_period(void *ctx, double ts) { ((plant_sim *)ctx)->ts = ts; }

void plant_sim_init(plant_sim *p, uint16_t counts_per_rev)
{
    p->phi = p->dphi = p->psi = p->dpsi = p->u = 0.0;
    p->ts = 1e-3;
    p->res = 2.0 * M_PI / counts_per_rev;
}

pc_plant plant_sim_interface(plant_sim *p)
{
    pc_plant q;
    q.read = sim_read;
    q.apply = sim_apply;
    q.output_off = sim_off;
    q.place = sim_place;
    q.set_period = sim_period;
    q.ctx = p;
    return q;
}
