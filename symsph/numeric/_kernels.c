/* Compiled per-point loops for the float evaluators of symsph (the bottom layer).
 *
 * The series of symsph.numeric.evaluator are truncated *per point*: a point with
 * phi = 1e-3 and K = 100 needs a handful of terms, one at the Nyquist wave a hundred.
 * That adaptivity is what makes the cost independent of N and small, and it needs a
 * compiled loop.  Every coefficient comes from the symbolic engine and every lattice
 * geometry (N, whether 1/phi is an integer, the offsets x_b of the breakpoints) from
 * symsph.core.geometry; these functions only combine them.  Tables of Bernoulli numbers,
 * factorials and bounds are filled once by symsph_init_tables (from Python, exactly).
 *
 * Term kinds: 0 = 1, 1 = cos, 2 = sin, 3 = sin^2(./2).
 * Arrays are C-contiguous doubles (int64 for integers, uint8 for flags); a table with
 * logical shape (a, b, c) is indexed [(i * b + j) * c + k].
 */

#define _GNU_SOURCE /* sincos */
#include <math.h>
#include <stdint.h>
#include <string.h>

#define POLY_ORDERS 25
#define NMAX 160
#define FOURIER_N 6
#define TWO_PI 6.283185307179586

static double B_SCALED[POLY_ORDERS];          /* B_i / i! (B_1 = -1/2) */
static double FACT[171];
static double INV[400];
static int FOURIER_TERMS[NMAX + 3];
static double INV_POW[NMAX + 3][FOURIER_N + 1];  /* (2 pi n)^-k */
static double BOUND[NMAX + 3];                 /* |B_k(x)|/k <= BOUND[k] on [0, 1] */

void symsph_init_tables(const double *b_scaled, const double *fact, const double *inv,
                        const int64_t *fourier_terms, const double *inv_pow, const double *bound)
{
    memcpy(B_SCALED, b_scaled, sizeof B_SCALED);
    memcpy(FACT, fact, sizeof FACT);
    memcpy(INV, inv, sizeof INV);
    for (int k = 0; k < NMAX + 3; k++) {
        FOURIER_TERMS[k] = (int)fourier_terms[k];
        for (int n = 0; n <= FOURIER_N; n++) INV_POW[k][n] = inv_pow[k * (FOURIER_N + 1) + n];
        BOUND[k] = bound[k];
    }
}

int symsph_table_sizes(int64_t *out)
{
    out[0] = POLY_ORDERS; out[1] = 171; out[2] = 400; out[3] = NMAX + 3; out[4] = FOURIER_N + 1;
    return 5;
}

static inline double int_power(double x, double s)
{
    int n = (int)s;
    if ((double)n == s && n >= 0 && n <= 8) {
        double v = 1.0;
        for (int i = 0; i < n; i++) v *= x;
        return v;
    }
    return pow(x, s);
}

/* B_k(x)/k!: polynomial form for small k, Fourier series above. */
static inline double bernoulli_scaled(int k, const double *xpow, const double *fc, const double *fs)
{
    if (k < POLY_ORDERS) {
        double acc = 0.0;
        for (int i = 0; i <= k; i++) acc += B_SCALED[i] * xpow[k - i];
        return acc;
    }
    double acc = 0.0;
    int r = k % 4;                         /* cos(2 pi n x - k pi/2) */
    for (int nn = FOURIER_TERMS[k]; nn > 0; nn--) {
        double v = (r == 0) ? fc[nn] : (r == 1) ? fs[nn] : (r == 2) ? -fc[nn] : -fs[nn];
        acc += v * INV_POW[k][nn];
    }
    return -2.0 * acc;
}

/* (B_k(x) - B_k(0)) / k! without cancellation for small x (k < POLY_ORDERS). */
static inline double bernoulli_shift(int k, const double *xpow)
{
    double acc = 0.0;
    for (int i = 0; i < k; i++) acc += B_SCALED[i] * xpow[k - i];
    return acc;
}

static inline void fourier_table(double x, double *fc, double *fs)
{
    double c1 = cos(TWO_PI * x), s1 = sin(TWO_PI * x);
    fc[0] = 1.0; fs[0] = 0.0;
    for (int j = 1; j <= FOURIER_N; j++) {
        fc[j] = fc[j - 1] * c1 - fs[j - 1] * s1;
        fs[j] = fs[j - 1] * c1 + fc[j - 1] * s1;
    }
}

static inline void x_powers(double x, double *xpow)
{
    xpow[0] = 1.0;
    for (int j = 1; j <= POLY_ORDERS; j++) xpow[j] = xpow[j - 1] * x * INV[j];
}

static inline double cycle(int r, double c, double s)
{
    return (r == 0) ? c : (r == 1) ? -s : (r == 2) ? -c : s;
}

/* T^(l)(y) (s2 = sin^2(y/2)); for cos the l = 0 value is -2 s2 (the split-off '1'). */
static inline double trig_derivative(int kind, int l, double cy, double sy, double s2)
{
    if (kind == 0) return l == 0 ? 1.0 : 0.0;
    int r = l % 4;
    if (kind == 1) return l == 0 ? -2.0 * s2 : cycle(r, cy, sy);
    if (kind == 2) return cycle(r, sy, -cy);
    if (l == 0) return s2;
    return -0.5 * cycle(r, cy, sy);
}

/* cos, sin of y/2 for y = omega b, b = p/s a multiple of 1/angle_den, by angle addition. */
static inline void half_angle(double omega, int64_t p, int64_t s, int64_t angle_den, double *c_half, double *s_half)
{
    double half = omega / (2.0 * (double)angle_den);
    double ch = cos(half), sh = sin(half), c = 1.0, sn = 0.0;
    int64_t steps = p * (angle_den / s);
    for (int64_t st = 0; st < steps; st++) {
        double c2 = c * ch - sn * sh;
        sn = sn * ch + c * sh;
        c = c2;
    }
    *c_half = c; *s_half = sn;
}

/* D for every point: L = I + D - phi F(0+)/2 (one term of one lattice sum).
 * jumps[b, m] = [r^(m)]_b / m!; m_top[b] the highest nonzero m; bern[rho, b, k] = B_k(x_b)/k
 * on integer lattices with N = rho (mod L); offsets[i, b] = x_b of point i. */
void symsph_lattice_correction(int64_t npts, const double *Ks, const double *phis, const uint8_t *on_int,
                               const int64_t *rho, const double *offsets, int kind, double nu, double pre_a,
                               double pre_s, int64_t nb, const int64_t *bp_p, int64_t mmax, const double *jumps,
                               const int64_t *m_top, const double *jump_sums, int64_t zf_rows, int64_t zf_cols,
                               const double *zf, int64_t bt_rows, int64_t kt, const double *bern,
                               int64_t angle_den, const int64_t *bp_s, double *out)
{
    double xpow[POLY_ORDERS + 1], fc[FOURIER_N + 1], fs[FOURIER_N + 1];
    double jh[64], tl[NMAX + 2], bcache[NMAX + 2];
    int have_tables = bt_rows > 0;
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], ph = phis[i];
        double omega = nu * TWO_PI / Kv, theta = omega * ph, A = pre_a * pow(Kv, pre_s);
        double total = 0.0, total_abs = 0.0, zero_freq = 0.0;
        int on = on_int[i];
        int64_t r_i = rho[i];
        int tl_ready = 0;
        tl[0] = 1.0;
        double r_theta = theta / TWO_PI;
        for (int64_t b = 0; b < nb; b++) {
            int64_t M = m_top[b];
            if (M < 0) continue;
            int origin = bp_p[b] == 0;
            double c_half, s_half;
            half_angle(omega, bp_p[b], bp_s[b], angle_den, &c_half, &s_half);
            double s2 = s_half * s_half, cy = 1.0 - 2.0 * s2, sy = 2.0 * s_half * c_half;
            double x = offsets[i * nb + b];
            int use_table = on && have_tables;
            int k_ready = 0;
            int zero_freq_here = kind == 1 && !(on && zf_rows > 0);
            if (!use_table || zero_freq_here) x_powers(x, xpow);
            int fourier_ready = 0;
            double pw = ph;
            for (int64_t m = 0; m <= M; m++) {
                jh[m] = jumps[b * mmax + m] * pw;   /* [r^(m)] phi^(m+1) / m! */
                pw *= ph;
            }
            if (zero_freq_here) {     /* zero-frequency part of the cos kind (the '1' of cos = 1 - 2 sin^2) */
                for (int64_t m = 0; m <= M; m++) {
                    if (jumps[b * mmax + m] != 0.0 && !(origin && m == 0)) {
                        double bsh;
                        if (m + 1 < POLY_ORDERS) {
                            bsh = bernoulli_shift((int)m + 1, xpow);
                        } else {
                            if (!fourier_ready) { fourier_table(x, fc, fs); fourier_ready = 1; }
                            bsh = bernoulli_scaled((int)m + 1, xpow, fc, fs);
                        }
                        zero_freq += jh[m] * bsh * FACT[m + 1] / (double)(m + 1);
                    }
                }
            }
            /* at the origin (x = 0, y = 0) a column m vanishes unless m has parity (T) + 1 */
            int parity = kind == 2 ? 0 : 1;
            double series = 0.0, absum = 0.0;
            for (int64_t m = 0; m <= M; m++) {
                if (jh[m] == 0.0) continue;
                if (origin && m % 2 != parity) continue;
                int l = (origin && m == 0) ? 1 : 0;
                while (l < NMAX - m) {
                    int k = (int)m + l + 1;
                    if (l > tl_ready) {
                        for (int ll = tl_ready + 1; ll <= l; ll++) tl[ll] = tl[ll - 1] * theta * INV[ll];
                        tl_ready = l;
                    }
                    /* rigorous tail bound: stop when the ratio of successive bounds is <= 1/2 and the
                       bound is below 1e-19 of what has been summed */
                    double bound = 2.0 * fabs(jh[m]) * tl[l] * BOUND[k];
                    if (r_theta * (double)(m + l + 2) <= 0.5 * (double)(l + 1) && bound <= 1e-19 * (absum + total_abs))
                        break;
                    double bk;
                    if (use_table && k < kt) {
                        bk = bern[(r_i * nb + b) * kt + k];
                    } else {
                        while (k_ready < k) {
                            k_ready++;
                            if (k_ready >= POLY_ORDERS && !fourier_ready) { fourier_table(x, fc, fs); fourier_ready = 1; }
                            if (k_ready >= kt || !use_table) {
                                if (use_table && k_ready < POLY_ORDERS) x_powers(x, xpow);
                                bcache[k_ready] = bernoulli_scaled(k_ready, xpow, fc, fs) * FACT[k_ready - 1];
                            }
                        }
                        bk = bcache[k];
                    }
                    double t = trig_derivative(kind, l, cy, sy, s2);
                    double term = jh[m] * tl[l] * t * bk;
                    series += term;
                    absum += fabs(term);
                    if (kind == 0) break;
                    l++;
                }
            }
            total += series;
            total_abs += absum;
        }
        if (kind == 1) {
            if (on && zf_rows > 0) {
                double pw = ph;
                for (int64_t m = 0; m < zf_cols; m++) {
                    zero_freq += zf[r_i * zf_cols + m] * pw / FACT[m];
                    pw *= ph;
                }
            } else {
                double pw = ph;
                for (int64_t m = 0; m < mmax; m++) {
                    double b0 = (m + 1 < POLY_ORDERS) ? B_SCALED[m + 1] * FACT[m + 1] / (double)(m + 1) : 0.0;
                    zero_freq += b0 * jump_sums[m] * pw / FACT[m];
                    pw *= ph;
                }
            }
            total += zero_freq;
        }
        out[i] = -A * total;
    }
}

/* I = A int r T(nu kappa q) dq: exact Taylor series below the switch, integration by parts above.
 * parts_ends[p] = (a, b), parts_vals[p, m] = (r^(m)(b), r^(m)(a)). */
void symsph_continuum_polynomial(int64_t npts, const double *Ks, int kind, double nu, double pre_a, double pre_s,
                                 int64_t nt, const double *taylor, int64_t npc, const double *parts_ends,
                                 int64_t pmax, const double *parts_vals, const int64_t *parts_deg, double plain,
                                 double kappa_switch, double *out)
{
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], kap = TWO_PI / Kv, A = pre_a * pow(Kv, pre_s);
        if (kap <= kappa_switch || kind == 0) {
            double acc = 0.0, pw = 1.0, absum = 0.0;
            for (int64_t p = 0; p < nt; p++) {
                double c = taylor[p];
                if (c != 0.0) {
                    double t = c * pw;
                    acc += t;
                    absum += fabs(t);
                    if (p > 6 && fabs(t) <= 1e-19 * absum) break;
                }
                pw *= kap;
            }
            out[i] = A * acc;
            continue;
        }
        double omega = nu * kap, re = 0.0, im = 0.0, inv = 1.0 / omega;
        for (int64_t pc = 0; pc < npc; pc++) {
            for (int e = 0; e < 2; e++) {
                double end = parts_ends[pc * 2 + (1 - e)];   /* e = 0: upper end b, e = 1: lower end a */
                double sign = e == 0 ? 1.0 : -1.0;
                double cw = cos(omega * end), sw = sin(omega * end), power = inv;
                for (int64_t m = 0; m <= parts_deg[pc]; m++) {
                    double val = parts_vals[(pc * pmax + m) * 2 + e];
                    if (val != 0.0) {
                        double c = sign * ((m % 2 == 0) ? 1.0 : -1.0) * val * power;
                        int r = (int)((m + 1) % 4);              /* (-i)^(m+1): 1, -i, -1, i */
                        if (r == 0) { re += c * cw; im += c * sw; }
                        else if (r == 1) { re += c * sw; im -= c * cw; }
                        else if (r == 2) { re -= c * cw; im -= c * sw; }
                        else { re -= c * sw; im += c * cw; }
                    }
                    power *= inv;
                }
            }
        }
        double val = (kind == 1) ? re : (kind == 2) ? im : 0.5 * plain - 0.5 * re;
        out[i] = A * val;
    }
}

/* sum_p c_p kappa^(low+p) where kappa <= kappa_switch (NaN elsewhere). */
void symsph_series_in_kappa(int64_t npts, const double *Ks, int64_t low, int64_t nc, const double *coeffs,
                            double kappa_switch, double *out)
{
    for (int64_t i = 0; i < npts; i++) {
        double kap = TWO_PI / Ks[i];
        if (kap > kappa_switch) { out[i] = NAN; continue; }
        double acc = 0.0, absum = 0.0, pw = 1.0;
        for (int64_t p = 0; p < nc; p++) {
            double t = coeffs[p] * pw;
            acc += t;
            absum += fabs(t);
            if (p > 6 && fabs(t) <= 1e-19 * absum && t != 0.0) break;
            pw *= kap;
        }
        out[i] = acc * pow(kap, (double)low);
    }
}

/* phi sum_{j=1}^{N} A T(nu k j dx) r(j phi) for small N (Horner in b - q). */
void symsph_direct_sum_polynomial(int64_t npts, const double *Ks, const double *phis, const int64_t *Ns,
                                  const uint8_t *on_int, int kind, double nu, double pre_a, double pre_s,
                                  int64_t npc, const double *piece_ends, int64_t ncoef, const double *piece_coeffs,
                                  const int64_t *piece_deg, double *out)
{
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], ph = phis[i];
        int64_t N = Ns[i];
        int on = on_int[i];
        if (on) ph = 1.0 / (double)N;
        double omega = nu * TWO_PI / Kv, A = pre_a * int_power(Kv, pre_s), acc = 0.0;
        for (int64_t jj = 1; jj <= N; jj++) {
            double qq = (on && jj == N) ? 1.0 : (double)jj * ph;   /* exactly the edge: outside [0, 1) */
            for (int64_t pc = 0; pc < npc; pc++) {
                double a = piece_ends[pc * 2], b = piece_ends[pc * 2 + 1];
                if (qq >= a && qq < b) {
                    double t = b - qq, v = 0.0;
                    for (int64_t c = 0; c <= piece_deg[pc]; c++) v = v * t + piece_coeffs[pc * ncoef + c];
                    double y = omega * qq, tv;
                    if (kind == 0) tv = 1.0;
                    else if (kind == 1) tv = cos(y);
                    else if (kind == 2) tv = sin(y);
                    else { double s = sin(0.5 * y); tv = s * s; }
                    acc += tv * v;
                    break;
                }
            }
        }
        out[i] = A * ph * acc;
    }
}

/* The full lattice sum A phi sum_{j>=1} r(j phi) T(nu k j dx) for short waves:
 * sum_j r(j phi) e^{i omega j phi} phi = -phi r(0) - sum_b e^{i omega b} sum_m phi^(m+1) [r^(m)]_b/m!
 * E_{x_b}^(m)(i theta), E_x(t) = e^{xt}/(e^t - 1); pcoef[d, c] are the coefficients of P_d(u),
 * d^d/dt^d u = P_d(u) for u = 1/(e^t - 1). */
void symsph_lattice_sum_eform(int64_t npts, const double *Ks, const double *phis, const uint8_t *on_int,
                              const int64_t *rho, const double *offsets, int kind, double nu, double pre_a,
                              double pre_s, int64_t nb, const int64_t *bp_p, const int64_t *bp_s, int64_t mmax,
                              const double *jumps, const int64_t *m_top, double origin_value, double plain,
                              int64_t bt_rows, int64_t kt, const double *bern, int64_t pcols, const double *pcoef,
                              double *out)
{
    double pu_re[66], pu_im[66], xpow[POLY_ORDERS + 1], fc[FOURIER_N + 1], fs[FOURIER_N + 1];
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], ph = phis[i];
        double omega = nu * TWO_PI / Kv, th = omega * ph, A = pre_a * pow(Kv, pre_s);
        int on = on_int[i];
        int64_t r_i = rho[i];
        /* u = 1/(e^{i th} - 1) = -1/2 - (i/2) cot(th/2) */
        double ur = -0.5, ui = -0.5 * cos(0.5 * th) / sin(0.5 * th);
        for (int64_t d = 0; d <= mmax; d++) {
            double vr = 0.0, vi = 0.0;
            for (int64_t c = d + 1; c >= 0; c--) {
                double nr = vr * ur - vi * ui + pcoef[d * pcols + c];
                vi = vr * ui + vi * ur;
                vr = nr;
            }
            pu_re[d] = vr;
            pu_im[d] = vi;
        }
        double exp_re = 0.0, exp_im = 0.0, zero = 0.0;
        for (int64_t b = 0; b < nb; b++) {
            int64_t M = m_top[b];
            if (M < 0) continue;
            double x = offsets[i * nb + b];
            double y = omega * (double)bp_p[b] / (double)bp_s[b];
            double cb = cos(y), sb = sin(y), cx = cos(x * th), sx = sin(x * th);
            double acc_re = 0.0, acc_im = 0.0;
            int xpow_ready = 0;
            double pw = ph;
            for (int64_t m = 0; m <= M; m++) {
                double jm = jumps[b * mmax + m] * pw;
                pw *= ph;
                if (jm == 0.0) continue;
                double er = 0.0, ei = 0.0, xp = 1.0;      /* E^(m) = e^{x t} sum_i C(m, i) x^(m-i) P_i(u) */
                for (int64_t ii = m; ii >= 0; ii--) {
                    double cmb = FACT[m] / (FACT[ii] * FACT[m - ii]);
                    er += cmb * xp * pu_re[ii];
                    ei += cmb * xp * pu_im[ii];
                    xp *= x;
                }
                acc_re += jm * er;
                acc_im += jm * ei;
                if (kind == 0 || kind == 3) {
                    double bk;
                    if (on && bt_rows > 0 && m + 1 < kt) {
                        bk = bern[(r_i * nb + b) * kt + m + 1];
                    } else {
                        if (!xpow_ready) { x_powers(x, xpow); fourier_table(x, fc, fs); xpow_ready = 1; }
                        bk = bernoulli_scaled((int)m + 1, xpow, fc, fs) * FACT[m];
                    }
                    zero += jm * bk;
                }
            }
            double er2 = acc_re * cx - acc_im * sx, ei2 = acc_re * sx + acc_im * cx;  /* times e^{i x th} e^{i y} */
            exp_re += er2 * cb - ei2 * sb;
            exp_im += er2 * sb + ei2 * cb;
        }
        double le_re = -ph * origin_value - exp_re, le_im = -exp_im, l0 = plain - ph * origin_value - zero;
        double val = (kind == 0) ? l0 : (kind == 1) ? le_re : (kind == 2) ? le_im : 0.5 * (l0 - le_re);
        out[i] = A * val;
    }
}

/* D on integer lattices from precomputed coefficient tables (the fast path):
 * sum_m phi^(m+1) [C0 T0 + cos y sum_l Cc theta^l + sin y sum_l Cs theta^l], tables of logical
 * shape (L, nb, M+1, LT); col_top[rho, b] the last nonzero column.  NaN where the series would
 * need more than LT terms (the caller falls back to the general kernel). */
void symsph_lattice_correction_integer(int64_t npts, const double *Ks, const double *phis, const int64_t *rho,
                                       int kind, double nu, double pre_a, double pre_s, int64_t nb,
                                       const int64_t *bp_p, const int64_t *bp_s, int64_t angle_den, int64_t mm,
                                       int64_t LT, const double *C0, const double *Cc, const double *Cs,
                                       const int64_t *col_top, const uint8_t *col_nonzero, int64_t zf_rows,
                                       int64_t zf_cols, const double *zf, int64_t M_all, double *out)
{
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], ph = phis[i];
        int64_t r_i = rho[i];
        double omega = nu * TWO_PI / Kv, theta = omega * ph, A = pre_a * int_power(Kv, pre_s);
        /* series length: (theta/2 pi)^L C(M + L, L) <= 1e-18 */
        double r = theta / TWO_PI, bound = r * (double)(M_all + 1);
        int64_t L = 1;
        while (bound > 1e-18 && L < LT - 1) {
            L++;
            bound *= r * (double)(M_all + L) / (double)L;
        }
        if (L >= LT - 1) { out[i] = NAN; continue; }
        double total = 0.0;
        for (int64_t b = 0; b < nb; b++) {
            int64_t top = col_top[r_i * nb + b];
            if (top < 0) continue;
            double c_half, s_half;
            half_angle(omega, bp_p[b], bp_s[b], angle_den, &c_half, &s_half);
            double s2 = s_half * s_half, cy = 1.0 - 2.0 * s2, sy = 2.0 * s_half * c_half;
            double t0 = (kind == 0) ? 1.0 : (kind == 1) ? -2.0 * s2 : (kind == 2) ? sy : s2;
            double acc = 0.0, pw = ph;
            for (int64_t m = 0; m <= top; m++) {
                int64_t base = (r_i * nb + b) * mm + m;
                if (!col_nonzero[base]) { pw *= ph; continue; }
                double col = C0[base] * t0;
                if (kind != 0) {
                    double sc = 0.0, ss = 0.0;
                    for (int64_t l = L; l > 0; l--) {
                        sc = (sc + Cc[base * LT + l]) * theta;
                        ss = (ss + Cs[base * LT + l]) * theta;
                    }
                    col += cy * sc + sy * ss;
                }
                acc += pw * col;
                pw *= ph;
            }
            total += acc;
        }
        if (kind == 1 && zf_rows > 0) {
            double pw = ph;
            for (int64_t m = 0; m < zf_cols; m++) {
                total += zf[r_i * zf_cols + m] * pw / FACT[m];
                pw *= ph;
            }
        }
        out[i] = -A * total;
    }
}

/* Double-double arithmetic (error-free transformations; exact with -ffp-contract=off). */
typedef struct { double hi, lo; } dd;

static inline void two_prod(double a, double b, double *hi, double *lo)
{
    const double split = 134217729.0;          /* 2^27 + 1 (Dekker) */
    double p = a * b;
    double ta = split * a, ah = ta - (ta - a), al = a - ah;
    double tb = split * b, bh = tb - (tb - b), bl = b - bh;
    *hi = p;
    *lo = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
}

static inline dd dd_norm(double a, double b)
{
    double s = a + b;
    dd r = {s, b - (s - a)};
    return r;
}

static inline dd dd_add(dd a, dd b)
{
    double s = a.hi + b.hi, bb = s - a.hi;
    double e = (a.hi - (s - bb)) + (b.hi - bb);
    return dd_norm(s, e + a.lo + b.lo);
}

static inline dd dd_mul(dd a, dd b)
{
    double p, e;
    two_prod(a.hi, b.hi, &p, &e);
    return dd_norm(p, e + (a.hi * b.lo + a.lo * b.hi));
}

static inline dd dd_of(double a) { dd r = {a, 0.0}; return r; }
static inline dd dd_neg(dd a) { dd r = {-a.hi, -a.lo}; return r; }

/* x = ceil(t) - t and u = 1 - x for t = p/(s phi) in double-double: a knot close to a lattice
 * point has x (or u) tiny, and its rounding in 1/phi would be all of it. */
static inline void offset_dd(double phi, int64_t p, int64_t s, dd *x, dd *u)
{
    double P_hi, P_lo, m_hi, m_lo;
    two_prod((double)s, phi, &P_hi, &P_lo);     /* s phi exactly */
    double t_hi = (double)p / P_hi;
    two_prod(t_hi, P_hi, &m_hi, &m_lo);
    double t_lo = (((double)p - m_hi) - m_lo - t_hi * P_lo) / P_hi;
    double c = ceil(t_hi);
    if (c == t_hi && t_lo > 0.0) c += 1.0;        /* t just above an integer rounded onto it */
    *x = dd_add(dd_of(c - t_hi), dd_of(-t_lo));
    *u = dd_add(dd_of(t_hi - (c - 1.0)), dd_of(t_lo));
}

/* Long waves (omega = nu 2 pi/K <= OMEGA_LONG): D from the moment series
 *   D = -A sum_p t_p omega^p sum_n phi^(n+1) sum_b beta_(n+1)(x_b) [g_p^(n)]_b,
 * beta_k = B_k(x)/k!, g_p = q^p r piecewise polynomial, t_p = tsign[p]/p! from T's Taylor
 * series.  Each power of omega is summed over the breakpoints first.  On integer lattices
 * G[rho, p, n] is that sum, exact and rounded once.  Elsewhere the part at reference offsets
 * y_b in {0, 1/2} is exact (E0[pattern, p, n], double-double) and the rest, sum_b H[p, b, n]
 * (beta_(n+1)(x_b) - beta_(n+1)(y_b)), comes from Bernoulli polynomials shifted to y_b, all in
 * double-double: near a lattice whose knots sit on lattice or half-lattice points the sum over
 * the knots cancels to low orders in the distance, and double precision would lose exactly
 * those digits.  Jabs[p, n] = sum_b |H| max|beta_(n+1)| bounds the p-th term; the series stops
 * when that bound is below 1e-20 of what has been summed and falling.  coef[0, j] = B_j/j!,
 * coef[1, j] = B_j(1/2)/j! (double-double pairs, j < POLY_ORDERS). */
void symsph_moment_correction(int64_t npts, const double *Ks, const double *phis, const uint8_t *on_int,
                              const int64_t *rho, const double *offsets, double nu, double pre_a, double pre_s,
                              int64_t np_, const int64_t *plist, const double *tsign, int64_t nb,
                              const int64_t *bp_p, const int64_t *bp_s, int64_t nn, const double *H,
                              int64_t n_pat, const double *E0, const double *Jabs, int64_t n_rho, const double *G,
                              const double *coef, double *out)
{
    double phpow[NMAX + 2], xpow[POLY_ORDERS + 1], fc[FOURIER_N + 1], fs[FOURIER_N + 1];
    double f0c[FOURIER_N + 1], f0s[FOURIER_N + 1], f5c[FOURIER_N + 1], f5s[FOURIER_N + 1];
    dd dbeta[8][NMAX + 2], zpow[POLY_ORDERS + 1], php[NMAX + 2], inv[POLY_ORDERS + 1];
    if (nn > NMAX || nb > 8) {
        for (int64_t i = 0; i < npts; i++) out[i] = NAN;
        return;
    }
    fourier_table(0.0, f0c, f0s);
    fourier_table(0.5, f5c, f5s);
    for (int j = 1; j <= POLY_ORDERS; j++) {      /* 1/j in double-double */
        double h = 1.0 / (double)j, p, e;
        two_prod(h, (double)j, &p, &e);
        inv[j] = dd_norm(h, ((1.0 - p) - e) / (double)j);
    }
    const int64_t half_stride = (int64_t)np_ * nn;
    for (int64_t i = 0; i < npts; i++) {
        double Kv = Ks[i], ph = phis[i];
        double omega = nu * TWO_PI / Kv, A = pre_a * int_power(Kv, pre_s);
        int table = on_int[i] && n_rho > 0;
        double pw = ph;
        for (int64_t n = 0; n < nn; n++) { phpow[n] = pw; pw *= ph; }
        int64_t pattern = 0;
        if (!table) {
            php[0] = dd_of(ph);
            for (int64_t n = 1; n < nn; n++) php[n] = dd_mul(php[n - 1], dd_of(ph));
            for (int64_t b = 0; b < nb; b++) {
                double x0 = offsets[i * nb + b];
                if (x0 == 0.0) {                 /* on a lattice point (the geometry's rule) */
                    for (int64_t n = 0; n < nn; n++) dbeta[b][n] = dd_of(0.0);
                    continue;
                }
                dd x, u;
                offset_dd(ph, bp_p[b], bp_s[b], &x, &u);
                /* reference offset y_b: 1/2 for a knot near a half-lattice point (when E0 has the
                   patterns), else 0 (or 1: the same for k >= 2) */
                int half = n_pat > 1 && fabs(x.hi - 0.5) < fmin(x.hi, u.hi);
                int near_one = !half && x.hi > 0.5;
                dd z = half ? dd_add(x, dd_of(-0.5)) : near_one ? u : x;
                if (half) pattern |= (int64_t)1 << b;
                const double *cf = coef + (half ? 2 * POLY_ORDERS : 0);
                zpow[0] = dd_of(1.0);
                for (int j = 1; j <= POLY_ORDERS; j++) zpow[j] = dd_mul(dd_mul(zpow[j - 1], z), inv[j]);
                int fourier_ready = 0;
                for (int64_t n = 0; n < nn; n++) {
                    int k = (int)n + 1;
                    dd v;
                    if (k == 1) {
                        v = half ? z : x;                /* B_1(x) - B_1(y) */
                    } else if (k < POLY_ORDERS) {
                        /* B_k(y + z) - B_k(y) = sum_{j<k} C(k, j) B_j(y) z^(k-j): no cancellation */
                        v = dd_of(0.0);
                        for (int j = 0; j < k; j++) {
                            dd c = {cf[2 * j], cf[2 * j + 1]};
                            v = dd_add(v, dd_mul(c, zpow[k - j]));
                        }
                        if (near_one && k % 2) v = dd_neg(v);   /* B_k(1 - u) = (-1)^k B_k(u) */
                    } else {                             /* phi^k is far below rounding here */
                        if (!fourier_ready) { fourier_table(x.hi, fc, fs); fourier_ready = 1; }
                        /* k >= POLY_ORDERS: the Fourier form, which does not read xpow */
                        v = dd_of(bernoulli_scaled(k, xpow, fc, fs) - (half ? bernoulli_scaled(k, xpow, f5c, f5s)
                                                                             : bernoulli_scaled(k, xpow, f0c, f0s)));
                    }
                    dbeta[b][n] = v;
                }
            }
        }
        double acc = 0.0, acc_abs = 0.0, w = 1.0, prev_bound = INFINITY;
        int64_t p_done = 0;
        for (int64_t ip = 0; ip < np_; ip++) {
            int64_t p = plist[ip];
            for (; p_done < p; p_done++) w *= omega * INV[p_done + 1];     /* omega^p / p! */
            double inner = 0.0, bound = 0.0;
            const double *Jrow = Jabs + ip * nn;
            if (table) {
                const double *Grow = G + (rho[i] * np_ + ip) * nn;
                for (int64_t n = 0; n < nn; n++) {
                    if (Grow[n] != 0.0) inner += phpow[n] * Grow[n];
                    bound += phpow[n] * Jrow[n];
                }
            } else {
                const double *Erow = E0 + 2 * (pattern * half_stride + ip * nn);
                dd total = dd_of(0.0);
                for (int64_t n = 0; n < nn; n++) {
                    if (Jrow[n] == 0.0) continue;
                    dd sum = {Erow[2 * n], Erow[2 * n + 1]};
                    for (int64_t b = 0; b < nb; b++) {
                        const double *h = H + 2 * ((ip * nb + b) * nn + n);
                        if (h[0] != 0.0) {
                            dd hv = {h[0], h[1]};
                            sum = dd_add(sum, dd_mul(dbeta[b][n], hv));
                        }
                    }
                    total = dd_add(total, dd_mul(php[n], sum));
                    bound += phpow[n] * Jrow[n];
                }
                inner = total.hi + total.lo;
            }
            double term = tsign[ip] * w * inner, tb = fabs(tsign[ip]) * w * bound;
            acc += term;
            acc_abs += fabs(term);
            if (acc_abs > 0.0 && tb <= 1e-20 * acc_abs && tb <= 0.5 * prev_bound) break;
            prev_bound = tb;
        }
        out[i] = -A * acc;
    }
}

/* Small integer lattices (1/phi = N <= N_SMALL): per point either the exact even series of
 * B = M - 1 in theta = k dx (long waves, theta <= theta_switch[t]) or direct sums (short waves).
 *
 * Table t (one lattice N): series[t, 0..ns) = (b_-1, b_0, ...) with B = b_-1/theta^2 + sum_k b_k theta^(2k);
 * terms term_first[t] .. term_first[t+1]: lambda index, kind, nu, weight (re, im), values
 * r_j = rvals[roff + j - 1] for j = 1..count; monomials mono_first[t] .. mono_first[t+1]:
 * coefficient (re, im) and exponents mono_exp[m * nlam + i].  theta^2 M = sum_m c_m prod_i
 * Lambda_i^e_mi with Lambda_i = sum_terms w sum_j r_j T(nu j theta). */
static void small_point(double th, int64_t t, int direct_ok, int64_t ns, const double *series,
                        const double *theta_switch, const int64_t *term_first, const int64_t *term_lam,
                        const int64_t *term_kind, const int64_t *term_nu, const double *term_w,
                        const int64_t *term_roff, const int64_t *term_count, const double *rvals, int64_t nlam,
                        const int64_t *mono_first, const double *mono_c, const int64_t *mono_exp,
                        double *M_out, double *B_out)
{
    double lam_re[8], lam_im[8];
    if (th <= theta_switch[t]) {
        /* series[t] = (b_-1, b_0, b_1, ...): B = b_-1 / theta^2 + sum_k b_k theta^(2k) */
        double x = th * th, acc = 0.0;
        for (int64_t k = ns - 1; k >= 1; k--) acc = acc * x + series[t * ns + k];
        if (series[t * ns] != 0.0) acc += series[t * ns] / x;
        *B_out = acc;
        *M_out = 1.0 + acc;
        return;
    }
    if (!direct_ok) { *M_out = NAN; *B_out = NAN; return; }
    for (int64_t l = 0; l < nlam; l++) { lam_re[l] = 0.0; lam_im[l] = 0.0; }
    for (int64_t tt = term_first[t]; tt < term_first[t + 1]; tt++) {
        int kind = (int)term_kind[tt];
        double a = (double)term_nu[tt] * th;
        double c1 = cos(a), s1 = sin(a), c = 1.0, s = 0.0, acc = 0.0;
        const double *r = rvals + term_roff[tt];
        for (int64_t j = 0; j < term_count[tt]; j++) {
            double c2 = c * c1 - s * s1;       /* cos, sin of (j+1) a by angle addition */
            s = s * c1 + c * s1;
            c = c2;
            double T;
            if (kind == 0) T = 1.0;
            else if (kind == 1) T = c;
            else if (kind == 2) T = s;
            else T = 0.5 * (1.0 - c);          /* sin^2(y/2) */
            acc += r[j] * T;
        }
        int64_t l = term_lam[tt];
        lam_re[l] += term_w[2 * tt] * acc;
        lam_im[l] += term_w[2 * tt + 1] * acc;
    }
    double f = 0.0;
    for (int64_t m = mono_first[t]; m < mono_first[t + 1]; m++) {
        double vr = mono_c[2 * m], vi = mono_c[2 * m + 1];
        for (int64_t l = 0; l < nlam; l++) {
            for (int64_t e = 0; e < mono_exp[m * nlam + l]; e++) {
                double nr = vr * lam_re[l] - vi * lam_im[l];
                vi = vr * lam_im[l] + vi * lam_re[l];
                vr = nr;
            }
        }
        f += vr;
    }
    *M_out = f / (th * th);
    *B_out = *M_out - 1.0;
}

/* One spacing phi (table t) for every point, theta = 2 pi phi / K computed here: the common
 * case of a sweep over K on one lattice costs one pass.  NaN where neither form applies. */
void symsph_small_lattice(int64_t npts, const double *Ks, const double *phis, const int64_t *table,
                          int64_t uniform, int64_t direct_max_table, int64_t ns, const double *series,
                          const double *theta_switch, const int64_t *term_first, const int64_t *term_lam,
                          const int64_t *term_kind, const int64_t *term_nu, const double *term_w,
                          const int64_t *term_roff, const int64_t *term_count, const double *rvals, int64_t nlam,
                          const int64_t *mono_first, const double *mono_c, const int64_t *mono_exp,
                          double *M_out, double *B_out)
{
    for (int64_t i = 0; i < npts; i++) {
        int64_t t = uniform ? table[0] : table[i];
        double ph = uniform ? phis[0] : phis[i];
        small_point(TWO_PI * ph / Ks[i], t, t <= direct_max_table, ns, series, theta_switch, term_first,
                    term_lam, term_kind, term_nu, term_w, term_roff, term_count, rvals, nlam, mono_first,
                    mono_c, mono_exp, M_out + i, B_out + i);
    }
}

/* ---- lattice sums folded over a Cartesian grid's mirrors (symsph.numeric.folded) ----------
 * npts folded points with grid coordinates g[p*d + j] >= 0 and weights w; per wave t[i*d + j]
 * (t_j = phi s_j k_j).  The per-axis tables are built once per wave (sum of the axes' lengths,
 * at most FOLD_MAX), then every point costs a few multiplications: the short-table path that
 * the BLAS contraction cannot beat (its per-call overhead is larger than the sum). */
#define FOLD_MAX 4096
#define FOLD_RESTART 4

typedef struct {
    int64_t d, npts;
    const double *t, *w;
    const int64_t *g, *shape;
    double *out;
} fold_args;

/* out[i] = sum_p w_p (1 - prod_j (1 - u_j(g_pj)))/2, u = 2 sin^2(g t/2), nested so that no
 * 1 - cos is formed: 1 - prod (1 - u) = u_0 + (1 - u_0)(u_1 + (1 - u_1) u_2). */
static void folded_sin2_range(int64_t lo, int64_t hi, const void *ctx)
{
    const fold_args *a = (const fold_args *)ctx;
    const int64_t d = a->d, npts = a->npts, *g = a->g, *shape = a->shape;
    const double *t = a->t, *w = a->w;
    double *out = a->out;
    double u[FOLD_MAX];
    int64_t off[3] = {0, 0, 0};
    for (int64_t j = 1; j < d; j++) off[j] = off[j - 1] + shape[j - 1];
    for (int64_t i = lo; i < hi; i++) {
        for (int64_t j = 0; j < d; j++) {
            /* sin(n t/2) by rotation from one sincos, restarted from sincos(n t/2) every
             * FOLD_RESTART steps: a rotation step adds an ulp, so every value is within a few
             * ulps (as sin of a rounded k.x is), and relative at long waves (no 1 - cos) */
            double half = 0.5 * t[i * d + j], s1, c1, sn = 0.0, cn = 1.0;
            sincos(half, &s1, &c1);
            for (int64_t n = 0; n < shape[j]; n++) {
                if (n % FOLD_RESTART == 0 && n) sincos(n * half, &sn, &cn);
                u[off[j] + n] = 2.0 * sn * sn;
                double next = sn * c1 + cn * s1;
                cn = cn * c1 - sn * s1;
                sn = next;
            }
        }
        /* compensated (Neumaier) summation: the weights change sign and the terms cancel to
         * a small M at waves shorter than the kernel, where a plain running sum of a few
         * thousand terms would lose three digits more than the pairwise sum of the BLAS path */
        double acc = 0.0, comp = 0.0;
        for (int64_t p = 0; p < npts; p++) {
            const int64_t *gp = g + p * d;
            double v = u[off[d - 1] + gp[d - 1]];
            for (int64_t j = d - 2; j >= 0; j--) {
                double uj = u[off[j] + gp[j]];
                v = uj + (1.0 - uj) * v;
            }
            double term = w[p] * v, sum = acc + term;
            comp += fabs(acc) >= fabs(term) ? (acc - sum) + term : (term - sum) + acc;
            acc = sum;
        }
        out[i] = 0.5 * (acc + comp);
    }
}

void symsph_folded_sin2(int64_t nw, int64_t d, const double *t, int64_t npts, const int64_t *g, const double *w,
                        const int64_t *shape, double *out)
{
    fold_args a = {d, npts, t, w, g, shape, out};
    folded_sin2_range(0, nw, &a); /* one thread: creating one costs more than these sums */
}

/* out[i*d + a] = sum_p b[p*d + a] sin(g_pa t_a) prod_{j != a} cos(g_pj t_j). */
static void folded_sin_range(int64_t lo, int64_t hi, const void *ctx)
{
    const fold_args *args = (const fold_args *)ctx;
    const int64_t d = args->d, npts = args->npts, *g = args->g, *shape = args->shape;
    const double *t = args->t, *b = args->w;
    double *out = args->out;
    double c[FOLD_MAX], s[FOLD_MAX];
    int64_t off[3] = {0, 0, 0};
    for (int64_t j = 1; j < d; j++) off[j] = off[j - 1] + shape[j - 1];
    for (int64_t i = lo; i < hi; i++) {
        for (int64_t j = 0; j < d; j++) {
            double angle = t[i * d + j], s1, c1, sn = 0.0, cn = 1.0;
            sincos(angle, &s1, &c1);
            for (int64_t n = 0; n < shape[j]; n++) { /* by rotation, restarted, as above */
                if (n % FOLD_RESTART == 0 && n) sincos(n * angle, &sn, &cn);
                c[off[j] + n] = cn;
                s[off[j] + n] = sn;
                double next = sn * c1 + cn * s1;
                cn = cn * c1 - sn * s1;
                sn = next;
            }
        }
        double acc[3] = {0.0, 0.0, 0.0}, comp[3] = {0.0, 0.0, 0.0};
        for (int64_t p = 0; p < npts; p++) {
            const int64_t *gp = g + p * d;
            const double *bp = b + p * d;
            for (int64_t a = 0; a < d; a++) {
                double v = bp[a];
                for (int64_t j = 0; j < d; j++) v *= (j == a) ? s[off[j] + gp[j]] : c[off[j] + gp[j]];
                double sum = acc[a] + v; /* compensated, as above */
                comp[a] += fabs(acc[a]) >= fabs(v) ? (acc[a] - sum) + v : (v - sum) + acc[a];
                acc[a] = sum;
            }
        }
        for (int64_t a = 0; a < d; a++) out[i * d + a] = acc[a] + comp[a];
    }
}

void symsph_folded_sin(int64_t nw, int64_t d, const double *t, int64_t npts, const int64_t *g, const double *b,
                       const int64_t *shape, double *out)
{
    fold_args a = {d, npts, t, b, g, shape, out};
    folded_sin_range(0, nw, &a);
}

/* ---- the whole float multiplier of a small folded lattice sum, per wave ------------------
 * For the common call (one spacing, a stack of waves) with a small folded table: the
 * direction's normalisation, the zone check (K >= K_min(direction)), t = phi s k, the sum
 * and the composition in one pass, so that a call costs little more than its sums.
 * mode 0: one scalar stage, M = -(C + V S)/|k|^2 with S = sum w (1 - prod(1 - u))/2;
 * mode 1: the same vector stage twice (div grad), M = |V g|^2/|k|^2.
 * Returns -1, or the index of the first wave that is not valid (non-finite or zero
 * direction, K outside (0, k_max], K below the zone's edge): the caller then takes the
 * checked path, which names the problem. */
int64_t symsph_folded_multiplier(int64_t nw, int64_t d, const double *K, const double *e, int64_t e_stride,
                                 int64_t nwalls, const double *walls, double phi, const double *scale,
                                 int64_t mode, double V, double constant, double k_max, int64_t npts,
                                 const int64_t *g, const double *w, const int64_t *shape, double *out)
{
    double u[FOLD_MAX], c[FOLD_MAX], s[FOLD_MAX];
    int64_t off[3] = {0, 0, 0};
    for (int64_t j = 1; j < d; j++) off[j] = off[j - 1] + shape[j - 1];
    const double eps4 = 4.0 * 2.220446049250313e-16;
    for (int64_t i = 0; i < nw; i++) {
        const double *ei = e + i * e_stride;
        double n2 = 0.0;
        for (int64_t j = 0; j < d; j++) n2 += ei[j] * ei[j];
        if (!(n2 > 0.0) || !(n2 < INFINITY) || !(K[i] > 0.0) || !(K[i] <= k_max)) return i;
        double inv = 1.0 / sqrt(n2), reach = 0.0, t[3];
        double k2 = (TWO_PI / K[i]) * (TWO_PI / K[i]); /* |k|^2, as the checked path divides by */
        for (int64_t m = 0; m < nwalls; m++) {
            double p = 0.0;
            for (int64_t j = 0; j < d; j++) p += ei[j] * inv * walls[j * nwalls + m];
            if (fabs(p) > reach) reach = fabs(p);
        }
        if (K[i] < TWO_PI * reach * phi * (1.0 - eps4)) return i;
        for (int64_t j = 0; j < d; j++) {
            t[j] = TWO_PI / K[i] * (ei[j] * inv) * scale[j];
        }
        if (mode == 0) {
            for (int64_t j = 0; j < d; j++) {
                double half = 0.5 * t[j], s1, c1, sn = 0.0, cn = 1.0;
                sincos(half, &s1, &c1);
                for (int64_t n = 0; n < shape[j]; n++) {
                    if (n % FOLD_RESTART == 0 && n) sincos(n * half, &sn, &cn);
                    u[off[j] + n] = 2.0 * sn * sn;
                    double next = sn * c1 + cn * s1;
                    cn = cn * c1 - sn * s1;
                    sn = next;
                }
            }
            double acc = 0.0, comp = 0.0;
            for (int64_t p = 0; p < npts; p++) {
                const int64_t *gp = g + p * d;
                double v = u[off[d - 1] + gp[d - 1]];
                for (int64_t j = d - 2; j >= 0; j--) {
                    double uj = u[off[j] + gp[j]];
                    v = uj + (1.0 - uj) * v;
                }
                double term = w[p] * v, sum = acc + term;
                comp += fabs(acc) >= fabs(term) ? (acc - sum) + term : (term - sum) + acc;
                acc = sum;
            }
            out[i] = -(constant + V * 0.5 * (acc + comp)) / k2;
        } else {
            for (int64_t j = 0; j < d; j++) {
                double s1, c1, sn = 0.0, cn = 1.0;
                sincos(t[j], &s1, &c1);
                for (int64_t n = 0; n < shape[j]; n++) {
                    if (n % FOLD_RESTART == 0 && n) sincos(n * t[j], &sn, &cn);
                    c[off[j] + n] = cn;
                    s[off[j] + n] = sn;
                    double next = sn * c1 + cn * s1;
                    cn = cn * c1 - sn * s1;
                    sn = next;
                }
            }
            double acc[3] = {0.0, 0.0, 0.0}, comp[3] = {0.0, 0.0, 0.0};
            for (int64_t p = 0; p < npts; p++) {
                const int64_t *gp = g + p * d;
                const double *bp = w + p * d;
                for (int64_t a = 0; a < d; a++) {
                    double v = bp[a];
                    for (int64_t j = 0; j < d; j++) v *= (j == a) ? s[off[j] + gp[j]] : c[off[j] + gp[j]];
                    double sum = acc[a] + v;
                    comp[a] += fabs(acc[a]) >= fabs(v) ? (acc[a] - sum) + v : (v - sum) + acc[a];
                    acc[a] = sum;
                }
            }
            double gg = 0.0;
            for (int64_t a = 0; a < d; a++) {
                double ga = V * (acc[a] + comp[a]);
                gg += ga * ga;
            }
            out[i] = gg / k2;
        }
    }
    return -1;
}
