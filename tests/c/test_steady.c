/* test_steady.c: the steady rule (steady.c) on synthetic series, with the definitions of weirlab/settle.py. */
#include "testutil.h"

int main(void)
{
    enum { N = 2001 };
    static double t[N], y[N];
    /* y relaxes exponentially to 0.5 with time constant 2 s, sampled every 0.01 s over 20 s */
    for (int i = 0; i < N; i++) t[i] = 0.01 * i, y[i] = 0.5 + 0.2 * exp(-t[i] / 2.0);
    SteadyResult r;
    const double W = 2.0, tol = 0.003, tmin = 4.0;
    CHECK(steady_check(t, y, N, W, tol, tmin, &r) == 1, "settles");
    /* first t >= tmin + 2W where the means of two windows W differ by < tol: computed here directly */
    double expect = NAN;
    for (int k = 0; k < N && isnan(expect); k++) {
        if (t[k] < tmin + 2 * W - 1e-12) continue;
        double a = 0, b = 0;
        int na = 0, nb = 0;
        for (int i = 0; i <= k; i++) {
            if (t[i] >= t[k] - 2 * W - 1e-12 && t[i] < t[k] - W - 1e-12) a += y[i], na++;
            else if (t[i] >= t[k] - W - 1e-12) b += y[i], nb++;
        }
        if (fabs(b / nb - a / na) < tol) expect = t[k];
    }
    printf("t_settled = %g s (direct %g s), mean %.5f, window [%g, %g]\n", r.t_settled, expect, r.mean, r.w0, r.w1);
    CHECK(fabs(r.t_settled - expect) < 0.0101, "t_settled %g vs %g", r.t_settled, expect);
    CHECK(fabs(r.w0 - (r.t_settled - W)) < 1e-12 && r.w1 == t[N - 1], "window");
    CHECK(r.t_settled >= tmin + 2 * W, "t_min respected");
    /* NaN samples are ignored; a series that keeps drifting never settles */
    for (int i = 0; i < N; i++) y[i] = i % 7 == 0 ? NAN : 0.001 * t[i] * t[i];
    CHECK(steady_check(t, y, N, W, tol, tmin, &r) == 0, "drifting series settled at %g", r.t_settled);
    return t_report();
}
