/* Standalone example: one follower's onboard controller, plain C, no Python.
 *
 * Links the generated kernel follower_onboard_method1 (generated/) and runs it for
 * EXAMPLE_STEPS controller periods on inputs recorded from a Python run (inputs.h,
 * written by `auvswarm c-inputs follower`). The controller state starts at
 * the recorded initial state and is advanced with the kernel's c_next, as on a
 * vehicle. Each line: the step, then tau (3), eta_hat (6), eta_hat_dot (6),
 * c_dot (33), c_next (33), in %.17g.
 */
#include <stdio.h>
#include <string.h>

#include "follower_onboard_method1.h"
#include "inputs.h"

#define NC 33
#define NOUT 5

int main(void) {
    static const int out_size[NOUT] = {3, 6, 6, NC, NC};
    const casadi_real *arg[follower_onboard_method1_SZ_ARG];
    casadi_real *res[follower_onboard_method1_SZ_RES];
    casadi_int iw[follower_onboard_method1_SZ_IW + 1];
    static casadi_real w[follower_onboard_method1_SZ_W + 1];
    double out[NOUT][NC];
    double c[NC];
    memcpy(c, in_c0, sizeof c);

    for (int k = 0; k < EXAMPLE_STEPS; ++k) {
        /* inputs in the kernel's order: att, c, nbr_eta, nbr_eta_dot, nbr_rel, deg, b,
           rel0, s0, d, prm, dt */
        arg[0] = in_att + k * ATT_SIZE;
        arg[1] = c;
        arg[2] = in_nbr_eta + k * NBR_ETA_SIZE;
        arg[3] = in_nbr_eta_dot + k * NBR_ETA_DOT_SIZE;
        arg[4] = in_nbr_rel + k * NBR_REL_SIZE;
        arg[5] = in_deg + k * DEG_SIZE;
        arg[6] = in_b + k * B_SIZE;
        arg[7] = in_rel0 + k * REL0_SIZE;
        arg[8] = in_s0 + k * S0_SIZE;
        arg[9] = in_d;
        arg[10] = in_prm;
        arg[11] = in_dt;
        for (int j = 0; j < NOUT; ++j) res[j] = out[j];
        if (follower_onboard_method1(arg, res, iw, w, 0) != 0) {
            fprintf(stderr, "kernel failed at step %d\n", k);
            return 1;
        }
        printf("%d", k);
        for (int j = 0; j < NOUT; ++j)
            for (int e = 0; e < out_size[j]; ++e) printf(" %.17g", out[j][e]);
        printf("\n");
        memcpy(c, out[4], sizeof c);   /* c_next: the controller's own state */
    }
    return 0;
}
