/* Standalone swarm: N followers' onboard programs exchanging messages, plain C, no Python.
 *
 * Links the generated onboard program follower_program_method1 and the generated plant
 * step plant_step_paper_5dof_m2 (generated/), and runs TICKS control ticks of the swarm
 * recorded by `auvswarm c-inputs swarm` (swarm_inputs.h). At each tick,
 * as sim/loop/deployed.py does under an ideal network (every tick, no delay, no loss):
 *   1. every follower's program writes its message from its state and receive buffer;
 *   2. the network: each receive buffer is cleared and every message a follower hears
 *      is added to it (the messages are already the buffer rows they add to), with its
 *      degree, and the leader's message where it hears the leader;
 *   3. every follower's program runs on its new buffer (torques, next controller
 *      state) and its plant advances over the tick with the torques held.
 * Each line: the tick, then the swarm state after it (NXF rows per follower), %.17g.
 */
#include <stdio.h>
#include <string.h>

#include "follower_program_method1.h"
#include "plant_step_paper_5dof_m2.h"
#include "swarm_inputs.h"

#define NC (NXF - NX)

static double X[N][NXF], rx[N][NRX], msg[N][NMSG];

/* One call of follower i's program at t; outputs to the given buffers. */
static int program(int i, double t, double *tau, double *c_next, double *msg_out) {
    const casadi_real *arg[follower_program_method1_SZ_ARG];
    casadi_real *res[follower_program_method1_SZ_RES];
    static double scratch[2][3];
    arg[0] = &X[i][3];               /* att: theta, psi */
    arg[1] = &X[i][0];               /* p */
    arg[2] = &X[i][NX];              /* c */
    arg[3] = rx[i];
    arg[4] = &t;
    arg[5] = &in_D_off[3 * i];
    arg[6] = in_prm;
    arg[7] = in_T;
    arg[8] = in_lp;                  /* the leader's plan */
    arg[9] = in_rec;                 /* recovery settings: off (model/recovery.py) */
    res[0] = tau; res[1] = c_next; res[2] = msg_out;
    res[3] = scratch[0]; res[4] = scratch[1];   /* tau_cmd, ref: not used here */
    return follower_program_method1(arg, res, 0, 0, 0);
}

static int exchange(double t) {
    double lead[NLEAD], p0[3];
    const casadi_real *arg[leader_message_SZ_ARG] = {&t, in_lp};
    casadi_real *res[leader_message_SZ_RES] = {lead, p0};
    if (leader_message(arg, res, 0, 0, 0)) return 1;
    memset(rx, 0, sizeof rx);
    for (int e = 0; e < NEDGES; ++e) {
        int j = in_src[e], i = in_dst[e];
        /* the last row, the age line, is a minimum: unused with recovery off */
        for (int r = 0; r < NMSG - 1; ++r) rx[i][RX_MSG + r] += msg[j][r];
        rx[i][RX_DEG] += 1.0;
    }
    for (int k = 0; k < NLEADER; ++k) {
        int i = in_leader[k];
        rx[i][RX_B] = 1.0;
        memcpy(&rx[i][RX_LEADER], lead, sizeof lead);
    }
    return 0;
}

static int advance(int i, double t, int k) {
    double tau[3], c_next[NC], x_next[NX], D[5], tau_a[3], unsent[NMSG];
    if (program(i, t, tau, c_next, unsent)) return 1;
    const casadi_real *arg[plant_step_paper_5dof_m2_SZ_ARG] = {
        X[i], tau, &in_dist[NDIST * M * (k * N + i)], &t, in_prm, in_T};
    casadi_real *res[plant_step_paper_5dof_m2_SZ_RES] = {x_next, D, tau_a};
    if (plant_step_paper_5dof_m2(arg, res, 0, 0, 0)) return 1;
    memcpy(X[i], x_next, sizeof x_next);
    memcpy(&X[i][NX], c_next, sizeof c_next);
    return 0;
}

int main(void) {
    double tau[3], c_next[NC];
    memcpy(X, in_X0, sizeof X);
    for (int k = 0; k < TICKS; ++k) {
        double t = k * in_T[0];
        for (int i = 0; i < N; ++i)
            if (program(i, t, tau, c_next, msg[i])) return 1;
        if (exchange(t)) return 1;
        for (int i = 0; i < N; ++i)
            if (advance(i, t, k)) { fprintf(stderr, "kernel failed at tick %d\n", k); return 1; }
        printf("%d", k + 1);
        for (int i = 0; i < N; ++i)
            for (int r = 0; r < NXF; ++r) printf(" %.17g", X[i][r]);
        printf("\n");
    }
    return 0;
}
