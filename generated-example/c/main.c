/*
 * The landing of the Rust main example (generated-example/src/main.rs), flown through the C
 * interface: the quadcopter hovers level at x = 0.5 m, y = -0.5 m, 1 m above the landing
 * point, at rest; each of 100 steps of 0.1 s solves the MPC problem from the state, applies
 * the first input to the controller's own model (quad_predict) and prints one line:
 *
 *     step status finish iterations polished u0 u1 u2 u3
 *
 * the inputs as the bits of their doubles in hexadecimal, so that the tests can hold them to
 * the Rust solver's bit for bit. A summary goes to standard error.
 *
 * Build (see the README): cargo build --release -p mpcgen-c-example, then
 *     cc -std=c99 -O2 -I generated-example/c generated-example/c/main.c \
 *         target/release/libmpcgen_c_example.a -lm -lpthread -ldl -o landing
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "quad.h"

#define STEPS 100

/* The solver's memory: static, so that it takes no stack (QUAD_SOLVER_BYTES bytes). */
static quad_solver solver;

static uint64_t bits(quad_real v) {
    uint64_t b = 0;
    memcpy(&b, &v, sizeof v);
    return b;
}

int main(void) {
    quad_real x[QUAD_NX] = {0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    quad_real u[QUAD_NU];
    quad_settings settings;
    quad_info info;
    int32_t code;
    int k, j, solved = 0, polished = 0;
    unsigned long iterations = 0;

    if (quad_init(&solver) != QUAD_OK || quad_get_settings(&solver, &settings) != QUAD_OK) {
        return 1;
    }
    settings.warm_start = true;
    if (quad_set_settings(&solver, &settings) != QUAD_OK) {
        return 1;
    }
    for (k = 0; k < STEPS; k++) {
        code = quad_solve(&solver, x, &info);
        if (code != QUAD_OK) {
            fprintf(stderr, "step %d: the solve was refused with code %d\n", k, (int)code);
            return 1;
        }
        quad_first_input(&solver, u);
        printf("%d %d %d %" PRIu32 " %d", k, (int)info.status, (int)info.finish,
               info.iterations, info.polished ? 1 : 0);
        for (j = 0; j < QUAD_NU; j++) {
            printf(" %016" PRIx64, bits(u[j]));
        }
        printf("\n");
        solved += info.status == QUAD_STATUS_SOLVED;
        polished += info.polished;
        iterations += info.iterations;
        quad_predict(x, u, x);
    }
    fprintf(stderr,
            "%d steps: %d solved, %d answered by the exact finish, %lu ADMM iterations; "
            "final altitude %.3e m\n",
            STEPS, solved, polished, iterations, (double)x[5]);
    return 0;
}
