/* Times a generated model's M + C + G + Q (four calls) against its forward dynamics (one call,
 * which builds M and the right-hand side in one pass and solves by LDL^T). Compiled by
 * scaling.py with -DMODEL=<name> -DHEADER="<name>.h"; prints one JSON line. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(name) CAT(MODEL, name)
#define UP(name) CAT(UPPER, name)

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(void) {
    double params[UP(_NPARAMS)];
    FN(_model) m;
    FN(_default_params)(params);
    if (FN(_init)(&m, params) != 0) return 1;
    enum { N = UP(_DOF), I = UP(_INPUTS), REPS = 20000 };
    static double q[N], u[N], tau[I], mm[N * N], c[N], g[N], f[N], a[N];
    double sink = 0.0, best_parts = 1e9, best_fd = 1e9;
    for (int round = 0; round < 7; round++) {
        double t0 = now();
        for (int r = 0; r < REPS; r++) {
            for (int i = 0; i < N; i++) { q[i] = 0.1 * ((r + i) % 7) - 0.3; u[i] = 0.05 * i; }
            FN(_mass_matrix)(&m, q, mm);
            FN(_coriolis)(&m, q, u, c);
            FN(_gravity)(&m, q, g);
            FN(_generalized_forces)(&m, q, tau, f);
            sink += mm[1] + c[0] + g[1] + f[0];
        }
        double t1 = now();
        for (int r = 0; r < REPS; r++) {
            for (int i = 0; i < N; i++) { q[i] = 0.1 * ((r + i) % 7) - 0.3; u[i] = 0.05 * i; }
            if (FN(_forward_dynamics)(&m, q, u, tau, a) != 0) return 2;
            sink += a[0];
        }
        double t2 = now();
        if ((t1 - t0) < best_parts) best_parts = t1 - t0;
        if ((t2 - t1) < best_fd) best_fd = t2 - t1;
    }
    printf("{\"mcgq_ns\": %.1f, \"forward_dynamics_ns\": %.1f, \"sink\": %g}\n",
           1e9 * best_parts / REPS, 1e9 * best_fd / REPS, sink);
    return 0;
}
