/* plant_sim.h -- a simple simulated pendulum for the host build of the C device (not for the MCU). */
#ifndef PLANT_SIM_H
#define PLANT_SIM_H
#include "../pendcon_device.h"

typedef struct {
    double phi, dphi, psi, dpsi;   /* [rad], [rad/s]: lower link from hanging, upper link absolute */
    double u;                      /* [V] held for the period */
    double ts;                     /* [s] period */
    double res;                    /* [rad/count] */
} plant_sim;

void plant_sim_init(plant_sim *p, uint16_t counts_per_rev);
pc_plant plant_sim_interface(plant_sim *p);
#endif
