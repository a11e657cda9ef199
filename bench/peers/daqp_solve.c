// DAQP's C library on the benchmark's QPs, without Python: daqp_solve_c DIR.
//
// Reads DIR/qp_CASE.txt for every case of DIR/cases.txt (the files daqp_solve.py reads) and
// flies each closed loop as an embedded C user of DAQP would: setup once per loop (H and C do
// not change), then for every QP `daqp_update_ldp` with the new f and bounds and `daqp_solve`,
// from DAQP's default cold start, its working set carried from one QP to the next. It times
// update and solve together, as a controller pays for them, with the same compiler flags as
// DAQP's own Python build. Best of three rounds per QP; writes DIR/daqp_c_CASE.txt, each line
// the time in microseconds and the first input. run.sh builds it against the DAQP sources of
// the version in requirements.txt.

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api.h"
#include "utils.h"

#define ROUNDS 3
// DAQP takes a large finite number for a missing bound.
#define FREE 1e30

static double *numbers(FILE *f, size_t count, const char *path) {
    double *v = calloc(count ? count : 1, sizeof(double));
    for (size_t i = 0; i < count; i++) {
        char word[64];
        if (fscanf(f, "%63s", word) != 1) {
            fprintf(stderr, "%s: ends early\n", path);
            exit(1);
        }
        v[i] = strtod(word, NULL);
    }
    return v;
}

static double clip(double v) { return v > FREE ? FREE : (v < -FREE ? -FREE : v); }

static double now_us(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e6 * (double)t.tv_sec + 1e-3 * (double)t.tv_nsec;
}

static void run_case(const char *dir, const char *name) {
    char path[4096];
    snprintf(path, sizeof path, "%s/qp_%s.txt", dir, name);
    FILE *f = fopen(path, "r");
    if (!f) {
        perror(path);
        exit(1);
    }
    int n, m, qps, nu, identity, steps;
    if (fscanf(f, "%d %d %d %d %d %d", &n, &m, &qps, &nu, &identity, &steps) != 6) {
        fprintf(stderr, "%s: no header\n", path);
        exit(1);
    }
    double *h = numbers(f, (size_t)n * n, path);
    double *c = numbers(f, (size_t)m * n, path);
    double **q = malloc(qps * sizeof *q), **lo = malloc(qps * sizeof *lo);
    double **hi = malloc(qps * sizeof *hi), **offset = malloc(qps * sizeof *offset);
    for (int k = 0; k < qps; k++) {
        q[k] = numbers(f, n, path);
        lo[k] = numbers(f, m, path);
        hi[k] = numbers(f, m, path);
        offset[k] = numbers(f, nu, path);
        free(numbers(f, nu, path));  // the exact first input, compare.py's business
        for (int i = 0; i < m; i++) {
            lo[k][i] = clip(lo[k][i]);
            hi[k][i] = clip(hi[k][i]);
        }
    }
    fclose(f);
    // DAQP minimises x'Hx/2 + f'x: the QP's H is doubled. With the input rows of C the
    // identity, they are DAQP's simple bounds (its first m - rows of A entries).
    for (int i = 0; i < n * n; i++) h[i] *= 2.0;
    int ms = identity ? n : 0;
    double *a = c + (size_t)ms * n;
    double *best = malloc(qps * sizeof *best), *first = malloc((size_t)qps * nu * sizeof *first);
    for (int k = 0; k < qps; k++) best[k] = INFINITY;
    double *x = malloc(n * sizeof *x), *lam = malloc(m * sizeof *lam);
    int *sense = malloc(m * sizeof *sense);
    for (int round = 0; round < ROUNDS; round++) {
        for (int start = 0; start < qps; start += steps) {
            memset(sense, 0, m * sizeof *sense);
            DAQPProblem qp = {n, m, ms, h, q[start], a, hi[start], lo[start], sense, NULL, 0, 0};
            DAQPWorkspace *work = calloc(1, sizeof *work);
            allocate_daqp_settings(work);
            double setup_time = 0.0;
            if (setup_daqp_main(&qp, work, &setup_time, 0) < 0) {
                fprintf(stderr, "%s: DAQP's setup failed\n", name);
                exit(1);
            }
            for (int k = start; k < qps && k < start + steps; k++) {
                qp.f = q[k];
                qp.bupper = hi[k];
                qp.blower = lo[k];
                DAQPResult res = {x, lam, 0, 0, 0, 0, 0, 0, 0};
                double t0 = now_us();
                int flag = daqp_update_ldp(DAQP_UPDATE_v | DAQP_UPDATE_d, work, &qp);
                if (flag >= 0) daqp_solve(&res, work);
                double t1 = now_us();
                if (t1 - t0 < best[k]) best[k] = t1 - t0;
                // The first input from the decision variable (u_0 = v_0 - K x0 where
                // prestabilised): the first nu rows of C, plus the file's offset.
                for (int j = 0; j < nu; j++) {
                    double u = offset[k][j];
                    for (int i = 0; i < n; i++) u += c[(size_t)j * n + i] * x[i];
                    first[(size_t)k * nu + j] = flag >= 0 && res.exitflag >= 1 ? u : NAN;
                }
            }
            free_daqp_workspace(work);
            free_daqp_ldp(work);
            free(work);
        }
    }
    snprintf(path, sizeof path, "%s/daqp_c_%s.txt", dir, name);
    FILE *out = fopen(path, "w");
    if (!out) {
        perror(path);
        exit(1);
    }
    for (int k = 0; k < qps; k++) {
        fprintf(out, "%e", best[k]);
        for (int j = 0; j < nu; j++) fprintf(out, " %e", first[(size_t)k * nu + j]);
        fprintf(out, "\n");
    }
    fclose(out);
    fprintf(stderr, "DAQP in C, %s: %d QPs\n", name, qps);
    for (int k = 0; k < qps; k++) {
        free(q[k]);
        free(lo[k]);
        free(hi[k]);
        free(offset[k]);
    }
    free(q), free(lo), free(hi), free(offset), free(h), free(c);
    free(best), free(first), free(x), free(lam), free(sense);
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "bench/peers/out";
    char path[4096];
    snprintf(path, sizeof path, "%s/cases.txt", dir);
    FILE *cases = fopen(path, "r");
    if (!cases) {
        perror(path);
        return 1;
    }
    char line[1024];
    while (fgets(line, sizeof line, cases)) {
        char *tab = strchr(line, '\t');
        if (tab) *tab = '\0';
        if (line[0]) run_case(dir, line);
    }
    fclose(cases);
    return 0;
}
