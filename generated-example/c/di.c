/*
 * Every function of the C interface of di.toml (a double integrator with soft bounds, rates,
 * an affine term and every run-time datum), in a closed loop of 100 steps and with each
 * refusal: the tests run the same sequence through the Rust API and hold this program's
 * output to it line by line. Each line is a label, the function's return code and what it
 * wrote, numbers as the bits of their doubles in hexadecimal.
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "di.h"

#define STEPS 100

static di_solver solver;

static void line(const char *label, int32_t code, const di_real *v, int n) {
    int i;
    printf("%s %d", label, (int)code);
    for (i = 0; i < n; i++) {
        uint64_t b = 0;
        memcpy(&b, &v[i], sizeof v[i]);
        printf(" %016" PRIx64, b);
    }
    printf("\n");
}

static void settings_line(const char *label, int32_t code, const di_settings *s) {
    di_real tolerances[3];
    tolerances[0] = s->eps_abs;
    tolerances[1] = s->eps_rel;
    tolerances[2] = s->eps_prim_inf;
    printf("%s %d %" PRIu32 " %d %d", label, (int)code, s->max_iter, s->warm_start ? 1 : 0,
           s->polish ? 1 : 0);
    line("", 0, tolerances, 3);
}

/* Solves from x and prints what the solve and every getter returned. */
static void solve_line(const di_real x[DI_NX]) {
    di_info info;
    di_real u[DI_NU], plan[DI_HORIZON * DI_NU], duals[DI_NC], states[DI_HORIZON * DI_NX];
    di_real residuals[3];
    int32_t code = di_solve(&solver, x, &info);
    if (code != DI_OK) {
        line("refused", code, x, 0);
        return;
    }
    residuals[0] = info.rho;
    residuals[1] = info.primal_residual;
    residuals[2] = info.dual_residual;
    printf("solve %d %d %" PRIu32 " %" PRIu32 " %" PRIu64 " %d", (int)info.status,
           (int)info.finish, info.iterations, info.repairs, info.finish_work,
           info.polished ? 1 : 0);
    line("", code, residuals, 3);
    line("first_input", di_first_input(&solver, u), u, DI_NU);
    line("inputs", di_inputs(&solver, plan), plan, DI_HORIZON * DI_NU);
    line("constraint_duals", di_constraint_duals(&solver, duals), duals, DI_NC);
    line("predicted_states", di_predicted_states(&solver, states), states, DI_HORIZON * DI_NX);
}

int main(void) {
    di_real x[DI_NX] = {0.8, 0.4};
    di_real u[DI_NU];
    di_real x_ref[DI_NX] = {0.2, 0.0}, u_ref[DI_NU] = {0.0};
    di_real x_traj[DI_HORIZON * DI_NX], u_traj[DI_HORIZON * DI_NU];
    di_real lo_u[DI_NU] = {1.0}, hi_u[DI_NU] = {-1.0};
    di_real lo_x[DI_NX] = {-5.0, -1.0}, hi_x[DI_NX] = {5.0, 1.0};
    di_real previous[DI_NU] = {0.3}, affine[DI_NX] = {0.0, -0.001};
    di_real not_finite[DI_NX] = {NAN, 0.0};
    di_settings settings, bad;
    int k;

    line("init", di_init(&solver), x, 0);
    settings_line("get_settings", di_get_settings(&solver, &settings), &settings);
    bad = settings;
    bad.eps_abs = 0.0;
    line("set_settings", di_set_settings(&solver, &bad), x, 0);
    bad = settings;
    bad.max_iter = 0;
    line("set_settings", di_set_settings(&solver, &bad), x, 0);
    settings_line("get_settings", di_get_settings(&solver, &settings), &settings);
    settings.max_iter = 400;
    settings.warm_start = true;
    line("set_settings", di_set_settings(&solver, &settings), x, 0);
    settings_line("get_settings", di_get_settings(&solver, &settings), &settings);

    line("set_state_reference", di_set_state_reference(&solver, x_ref), x, 0);
    line("set_input_reference", di_set_input_reference(&solver, u_ref), x, 0);
    solve_line(x);
    for (k = 0; k < DI_HORIZON; k++) {
        x_traj[2 * k] = 0.05 * k;
        x_traj[2 * k + 1] = 0.0;
        u_traj[k] = 0.01 * k;
    }
    line("set_state_reference_trajectory", di_set_state_reference_trajectory(&solver, x_traj),
         x, 0);
    line("set_input_reference_trajectory", di_set_input_reference_trajectory(&solver, u_traj),
         x, 0);

    /* Refused: lo > hi, then a finite bound on the position, which has no row. */
    line("set_input_bounds", di_set_input_bounds(&solver, lo_u, hi_u), x, 0);
    line("set_state_bounds", di_set_state_bounds(&solver, lo_x, hi_x), x, 0);
    solve_line(x);
    lo_u[0] = -1.5;
    hi_u[0] = 1.5;
    lo_x[0] = -INFINITY;
    hi_x[0] = INFINITY;
    lo_x[1] = -0.8;
    hi_x[1] = 0.8;
    line("set_input_bounds", di_set_input_bounds(&solver, lo_u, hi_u), x, 0);
    line("set_state_bounds", di_set_state_bounds(&solver, lo_x, hi_x), x, 0);
    line("set_previous_input", di_set_previous_input(&solver, previous), x, 0);
    line("set_affine_term", di_set_affine_term(&solver, affine), x, 0);

    for (k = 0; k < STEPS; k++) {
        solve_line(x);
        di_first_input(&solver, u);
        line("predict", di_predict(x, u, x), x, DI_NX);
        di_set_previous_input(&solver, u);
    }

    /* Refused solves: each leaves the solver as it was, so the next line repeats the last. */
    solve_line(not_finite);
    line("first_input", di_first_input(&solver, u), u, DI_NU);
    not_finite[0] = x_ref[0];
    not_finite[1] = NAN;
    di_set_state_reference(&solver, not_finite);
    solve_line(x);
    di_set_state_reference(&solver, x_ref);
    previous[0] = NAN;
    di_set_previous_input(&solver, previous);
    solve_line(x);
    di_set_previous_input(&solver, u);
    affine[1] = INFINITY;
    di_set_affine_term(&solver, affine);
    solve_line(x);
    affine[1] = -0.001;
    di_set_affine_term(&solver, affine);
    solve_line(x);

    /* NULL pointers: -1 from every function, and nothing written. (Misaligned ones, which C
     * cannot make without undefined behaviour, are tested from Rust.) */
    printf("null %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d\n", (int)di_init(NULL),
           (int)di_solve(NULL, x, NULL), (int)di_solve(&solver, NULL, NULL),
           (int)di_first_input(&solver, NULL), (int)di_inputs(NULL, NULL),
           (int)di_constraint_duals(NULL, NULL), (int)di_set_state_reference(&solver, NULL),
           (int)di_set_input_reference(NULL, u_ref),
           (int)di_set_state_reference_trajectory(&solver, NULL),
           (int)di_set_input_reference_trajectory(NULL, u_traj),
           (int)di_set_input_bounds(&solver, lo_u, NULL),
           (int)di_set_state_bounds(&solver, NULL, hi_x), (int)di_predicted_states(&solver, NULL),
           (int)di_set_previous_input(&solver, NULL), (int)di_set_affine_term(NULL, affine),
           (int)di_get_settings(&solver, NULL), (int)di_set_settings(&solver, NULL));
    /* No info asked for: the solve still runs. */
    line("solve_without_info", di_solve(&solver, x, NULL), x, 0);
    line("first_input", di_first_input(&solver, u), u, DI_NU);
    return 0;
}
