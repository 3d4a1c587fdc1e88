/* Time per call of the generated C forward dynamics, double against float (the unicycle).
   Run: benches/c_speed.sh (from the project root). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "unicycle.h"
#include "unicycle_f32.h"

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void)
{
    const long n = 20000000;
    double p[UNICYCLE_NPARAMS], q[5] = {0.1, 0.2, 0.3, 0.4, 0.5}, u[5] = {1.0, 0.5, -0.3, 0.2, 3.0};
    double tau[2] = {0.1, 0.2}, out[5], acc = 0.0, t0;
    float qf[5] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f}, uf[5] = {1.0f, 0.5f, -0.3f, 0.2f, 3.0f};
    float tauf[2] = {0.1f, 0.2f}, outf[5];
    unicycle_model m;
    unicycle_f32_model mf;
    long i;
    unicycle_default_params(p);
    if (unicycle_init(&m, p) != 0 || unicycle_f32_init(&mf, p) != 0) {
        return 1;
    }
    t0 = seconds();
    for (i = 0; i < n; ++i) {
        q[1] = 0.2 + 1e-9 * (double)(i & 7); /* keep the call from being hoisted */
        acc += unicycle_forward_dynamics(&m, q, u, tau, out) + out[0];
    }
    printf("unicycle_forward_dynamics (double): %.1f ns\n", (seconds() - t0) / (double)n * 1e9);
    t0 = seconds();
    for (i = 0; i < n; ++i) {
        qf[1] = 0.2f + 1e-7f * (float)(i & 7);
        acc += unicycle_f32_forward_dynamics(&mf, qf, uf, tauf, outf) + outf[0];
    }
    printf("unicycle_f32_forward_dynamics (float): %.1f ns\n", (seconds() - t0) / (double)n * 1e9);
    return acc == 0.0; /* use the results */
}
