/* steady.c: the steady-head rule shared with OpenFOAM (weirlab/settle.py), same definitions:
 * at a sample time t_k >= t_min + 2W (and t_k - t_first >= 2W), the means of y over [t_k - 2W, t_k - W) and
 * [t_k - W, t_k] differ by less than tol; t_settled is the first such t_k, the settled value is the mean (and
 * standard deviation) over [t_settled - W, t_end]. NaN samples are ignored. Returns 1 if settled. */
#include <math.h>
#include <stdlib.h>

#include "sph.h"

static int lower_bound(const double *t, int n, double v)
{
    int lo = 0, hi = n;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t[mid] < v) lo = mid + 1;
        else hi = mid;
    }
    return lo;
}

int steady_check(const double *tin, const double *yin, int nin, double W, double tol, double tmin,
                 SteadyResult *res)
{
    res->settled = 0;
    res->t_settled = res->w0 = res->w1 = res->mean = res->std = NAN;
    double *t = malloc(sizeof(double) * (size_t)(nin + 1)), *y = malloc(sizeof(double) * (size_t)(nin + 1));
    double *c = malloc(sizeof(double) * (size_t)(nin + 2));
    int n = 0;
    for (int i = 0; i < nin; i++)
        if (isfinite(tin[i]) && isfinite(yin[i])) t[n] = tin[i], y[n] = yin[i], n++;
    c[0] = 0.0;
    for (int i = 0; i < n; i++) c[i + 1] = c[i] + y[i];
    for (int k = 0; k < n; k++) {
        const double tk = t[k];
        if (tk < tmin + 2.0 * W || tk - t[0] < 2.0 * W) continue;
        int i0 = lower_bound(t, n, tk - 2.0 * W), i1 = lower_bound(t, n, tk - W), i2 = k + 1;
        if (i1 <= i0 || i2 <= i1) continue;
        double m_old = (c[i1] - c[i0]) / (i1 - i0), m_new = (c[i2] - c[i1]) / (i2 - i1);
        if (fabs(m_new - m_old) < tol) {
            res->settled = 1;
            res->t_settled = tk;
            res->w0 = tk - W;
            res->w1 = t[n - 1];
            double sum = 0, sum2 = 0;
            int m = 0;
            for (int i = 0; i < n; i++)
                if (t[i] >= tk - W) sum += y[i], m++;
            res->mean = sum / m;
            for (int i = 0; i < n; i++)
                if (t[i] >= tk - W) sum2 += (y[i] - res->mean) * (y[i] - res->mean);
            res->std = sqrt(sum2 / m);
            break;
        }
    }
    free(t), free(y), free(c);
    return res->settled;
}
