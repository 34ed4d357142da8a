/* Optional accelerator of the vbr codec: its decoder and the encoder's inner loops, in C.
 * mocapterm.codecs falls back to numpy for each when this module is not built, and the
 * tests check that both give the same results (decodes bit for bit, encoded bytes).
 *
 * Decoding:
 * decode(codec_data, n_joints, chunks, counts, steps, start, stop)
 *     -> (rotations, translations, scales or None) as bytearrays of float64,
 *        [stop - start, n_joints, 4 | 3 | 3]
 *   chunks: the bytes of consecutive chunks, counts: their frames; rows [start, stop) of
 *   their concatenation are returned. steps: float64 grid steps by code (the table of
 *   vbr_tracks.step_of, so both decoders use the very same numbers). Raises ValueError with
 *   the numpy decoder's message when the data are not valid.
 *
 * Encoding (vbr_stream, vbr_tracks, vbr_probe):
 *   chunk_bits, write_chunks: the bits and the bytes of the chunks of a track on a grid;
 *   rebuild_rotations: the decoder's rotations of a track on a grid;
 *   rigid_trial, rigid_keep, vertex_errors: the error probe's trial of one track, the
 *   keeping of a kept one, and the vertices and errors of a whole candidate.
 *
 * Layouts (docs/compression.md; vbr_clip.py and vbr_stream.py write them with numpy too): a
 * bit stream is a varint (the length of its unary part in bits), the unary bits, then the
 * fixed-width bits, all MSB first. Decoded numbers equal the numpy decoder's bit for bit:
 * the same operations in the same order (built with -ffp-contract=off so that no multiply
 * and add are fused), the same libm sin, cos and sqrt.
 */
#define PY_SSIZE_T_CLEAN
#define _GNU_SOURCE              /* sincos */
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

#define REF_MAX 511              /* (1 << (REF_BITS - 1)) - 1 */
#define MAX_K 31
#define MAX_WIDTH 62
#define MAX_OFFSET 15
#define MAX_CODE 255
#define N_STEPS (MAX_CODE + MAX_OFFSET + 1)
#define QUAT_EPS 1e-12
#define BIG_UNARY ((uint64_t)1 << 40)

enum { ROTATION = 0, TRANSLATION = 1, SCALE = 2 };
enum { DEFAULT = 0, CONSTANT = 1, ANIMATED = 2 };

/* --- bit streams ------------------------------------------------------------------------- */

typedef struct {
    const uint8_t *d;
    Py_ssize_t nbytes;
    Py_ssize_t upos, uend;       /* unary bits [upos, uend) */
    Py_ssize_t fpos, fend;       /* fixed-width bits [fpos, fend) */
    const char *error;
} Reader;

/* Eight bytes from `byte` on as a big-endian word, zeros past the end. */
static inline uint64_t peek64(const uint8_t *d, Py_ssize_t nbytes, Py_ssize_t byte) {
    if (byte + 8 <= nbytes) {
        uint64_t v;
        memcpy(&v, d + byte, 8);
        return __builtin_bswap64(v);
    }
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v = (v << 8) | (byte + i < nbytes ? d[byte + i] : 0);
    return v;
}

static inline uint64_t bits_at(const uint8_t *d, Py_ssize_t nbytes, Py_ssize_t pos, int w) {
    if (w == 0) return 0;
    if (w > 56) return (bits_at(d, nbytes, pos, w - 32) << 32) | bits_at(d, nbytes, pos + w - 32, 32);
    return (peek64(d, nbytes, pos >> 3) << (pos & 7)) >> (64 - w);
}

static int reader_init(Reader *r, const uint8_t *d, Py_ssize_t nbytes) {
    uint64_t n = 0;
    int shift = 0, at = -1, huge = 0;
    r->d = d;
    r->nbytes = nbytes;
    r->error = NULL;
    for (Py_ssize_t i = 0; i < nbytes && i < 10; i++) {
        uint64_t b = d[i] & 0x7F;
        if (shift >= 64 || (shift > 57 && (b >> (64 - shift)))) huge |= b != 0;
        else n |= b << shift;
        shift += 7;
        if (!(d[i] & 0x80)) { at = (int)i + 1; break; }
    }
    if (at < 0) { r->error = "bad length field at the start of a bit stream"; return -1; }
    Py_ssize_t bits = 8 * (nbytes - at);
    if (huge || n > (uint64_t)bits) { r->error = "bit stream shorter than its unary part"; return -1; }
    r->upos = 8 * (Py_ssize_t)at;
    r->uend = r->upos + (Py_ssize_t)n;
    r->fpos = r->uend;
    r->fend = 8 * nbytes;
    return 0;
}

static inline int read_fixed(Reader *r, int w, uint64_t *out) {
    if (w < 0 || w > MAX_WIDTH) { r->error = "bad bit width in a stream"; return -1; }
    if (r->fpos + w > r->fend) { r->error = "bit stream ends early"; return -1; }
    *out = bits_at(r->d, r->nbytes, r->fpos, w);
    r->fpos += w;
    return 0;
}

/* The next unary code: the zeros before the next 1 bit of the unary part. */
static inline int read_unary(Reader *r, uint64_t *q) {
    Py_ssize_t pos = r->upos;
    while (pos < r->uend) {
        int off = (int)(pos & 7);
        uint64_t x = peek64(r->d, r->nbytes, pos >> 3) << off;
        if (x) {
            Py_ssize_t one = pos + __builtin_clzll(x);
            if (one >= r->uend) break;
            *q = (uint64_t)(one - r->upos);
            if (*q >= BIG_UNARY) { r->error = "bad unary code in a stream"; return -1; }
            r->upos = one + 1;
            return 0;
        }
        pos += 64 - off;
    }
    r->error = "bit stream ends early (unary codes)";
    return -1;
}

static inline int64_t unzigzag(uint64_t z) {
    return (int64_t)((z >> 1) ^ (0 - (z & 1)));     /* no branch: the signs are a coin toss */
}

static inline uint64_t load_be(const uint8_t *p) {
    uint64_t v;
    memcpy(&v, p, 8);
    return __builtin_bswap64(v);
}

/* n Rice codes of parameter k, zigzag-decoded into e. The fast loop keeps each stream's next
 * bits in a word (the bits past the valid ones are zeros, so a word of zeros means "reload")
 * while its 8-byte loads stay inside the buffer; the rest (and every error) goes through
 * read_unary and read_fixed. */
static int read_rice(Reader *r, int k, int64_t *e, Py_ssize_t n) {
    const uint8_t *d = r->d;
    Py_ssize_t up = r->upos, fp = r->fpos, i = 0;
    const Py_ssize_t last = r->nbytes - 8;         /* the last byte an 8-byte load may start at */
    uint64_t uw = 0, fw = 0;
    int favail = 0;
    for (; i < n; i++) {
        if (!uw) {
            if ((up >> 3) > last) break;
            uw = load_be(d + (up >> 3)) << (up & 7);
            if (!uw) break;                            /* a code longer than the word */
        }
        int z = __builtin_clzll(uw);
        if (up + z >= r->uend || fp + k > r->fend) break;
        uint64_t low = 0;
        if (k) {
            if (favail < k) {
                if ((fp >> 3) > last) break;
                fw = load_be(d + (fp >> 3)) << (fp & 7);
                favail = 64 - (int)(fp & 7);
            }
            low = fw >> (64 - k);
            fw <<= k;
            favail -= k;
        }
        e[i] = unzigzag(((uint64_t)z << k) | low);
        up += z + 1;
        fp += k;
        uw = z == 63 ? 0 : uw << (z + 1);
    }
    r->upos = up;
    r->fpos = fp;
    for (; i < n; i++) {
        uint64_t q, low;
        if (read_unary(r, &q) || read_fixed(r, k, &low)) return -1;
        e[i] = unzigzag((q << k) | low);
    }
    return 0;
}

/* Passes over n Rice codes of parameter k (their unary ends counted a word at a time). */
static int skip_rice(Reader *r, int k, Py_ssize_t n) {
    if (n <= 0) return 0;
    if (r->fpos + (Py_ssize_t)k * n > r->fend) { r->error = "bit stream ends early"; return -1; }
    r->fpos += (Py_ssize_t)k * n;
    Py_ssize_t up = r->upos;
    while (n > 0) {
        if (up >= r->uend) { r->error = "bit stream ends early (unary codes)"; return -1; }
        int off = (int)(up & 7);
        uint64_t x = peek64(r->d, r->nbytes, up >> 3) << off;
        Py_ssize_t valid = 64 - off;
        if (valid > r->uend - up) {
            valid = r->uend - up;
            x &= ~(uint64_t)0 << (64 - valid);
        }
        int ones = __builtin_popcountll(x);
        if (ones < n) {
            n -= ones;
            up += valid;
            continue;
        }
        for (; n > 1; n--) x &= ~((uint64_t)1 << (63 - __builtin_clzll(x)));   /* drop the top one */
        up += __builtin_clzll(x) + 1;
        n = 0;
    }
    r->upos = up;
    return 0;
}

/* --- rotations (the arithmetic of core.quat, in its order) -------------------------------- */

/* glibc's sincos gives sin's and cos's very results (the same routines), at one reduction */
static inline void sin_cos(double a, double *s, double *c) {
#if defined(__GLIBC__)
    sincos(a, s, c);
#else
    *s = sin(a);
    *c = cos(a);
#endif
}

static inline void quat_exp(const double h[3], double q[4]) {
    double a = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]), s, c;
    sin_cos(a, &s, &c);
    double sinc = a < QUAT_EPS ? 1.0 : s / a;
    q[0] = c;
    q[1] = h[0] * sinc;
    q[2] = h[1] * sinc;
    q[3] = h[2] * sinc;
}

static inline void quat_mul(const double a[4], const double b[4], double out[4]) {
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

/* --- clip data ----------------------------------------------------------------------------- */

typedef struct {
    int kind, joint, code;
    double ref[4];               /* rotations: the reference quaternion */
} Animated;

typedef struct {
    int version, has_scales, n_joints, n_animated;
    Animated *animated;
    double *rot_base, *trans_base, *scale_base;   /* [J, 4], [J, 3], [J, 3]: constants, defaults */
} Clip;

static void clip_free(Clip *c) {
    free(c->animated);
    free(c->rot_base);
    free(c->trans_base);
    free(c->scale_base);
}

static void constant_value(int kind, const int64_t c[3], double step, double *out) {
    double v[3] = {(double)c[0] * step, (double)c[1] * step, (double)c[2] * step};
    if (kind == ROTATION) {
        double h[3] = {v[0] / 2.0, v[1] / 2.0, v[2] / 2.0};
        quat_exp(h, out);
    } else {
        for (int i = 0; i < 3; i++) out[i] = kind == SCALE ? v[i] + 1.0 : v[i];
    }
}

/* Returns 0, or -1 with r->error set (or a Python error raised: then r->error is NULL). */
static int read_clip(Reader *r, int n_joints, const double *steps, Clip *c) {
    uint64_t v;
    memset(c, 0, sizeof *c);
    c->n_joints = n_joints;
    if (read_fixed(r, 8, &v)) return -1;
    c->version = (int)v;
    if (read_fixed(r, 1, &v)) return -1;
    c->has_scales = (int)v;
    if (c->version != 1 && c->version != 2) return 1;   /* named by the caller */
    Py_ssize_t J = n_joints, T = J * (c->has_scales ? 3 : 2);
    int *kinds = calloc(T ? T : 1, sizeof *kinds), *codes = calloc(T ? T : 1, sizeof *codes);
    int64_t *consts = NULL;
    int *widths = NULL;
    c->animated = calloc(T ? T : 1, sizeof *c->animated);
    c->rot_base = malloc((J ? J : 1) * 4 * sizeof(double));
    c->trans_base = calloc(J ? J * 3 : 1, sizeof(double));
    c->scale_base = malloc((J ? J : 1) * 3 * sizeof(double));
    int rc = -1;
    if (!kinds || !codes || !c->animated || !c->rot_base || !c->trans_base || !c->scale_base) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t j = 0; j < J; j++) {
        double *q = c->rot_base + 4 * j, *s = c->scale_base + 3 * j;
        q[0] = 1.0; q[1] = q[2] = q[3] = 0.0;
        s[0] = s[1] = s[2] = 1.0;
    }
    Py_ssize_t n_const = 0, n_rot = 0;
    for (Py_ssize_t i = 0; i < T; i++) {
        if (read_fixed(r, 2, &v)) goto done;
        kinds[i] = (int)v;
    }
    for (Py_ssize_t i = 0; i < T; i++) {
        if (kinds[i] > ANIMATED) { r->error = "bad track kind in vbr data"; goto done; }
        n_const += kinds[i] == CONSTANT;
        n_rot += kinds[i] == ANIMATED && i < J;
    }
    for (Py_ssize_t i = 0; i < T; i++) {
        if (kinds[i] != DEFAULT) {
            if (read_fixed(r, 8, &v)) goto done;
            codes[i] = (int)v;
        }
    }
    widths = calloc(n_const ? n_const : 1, sizeof *widths);
    consts = calloc(n_const ? 3 * n_const : 1, sizeof *consts);
    if (!widths || !consts) { PyErr_NoMemory(); goto done; }
    for (Py_ssize_t i = 0; i < n_const; i++) {
        if (read_fixed(r, 6, &v)) goto done;
        widths[i] = (int)v;
    }
    for (Py_ssize_t i = 0; i < n_const; i++) {
        if (widths[i] > MAX_WIDTH) { r->error = "bad bit width in a stream"; goto done; }
    }
    for (Py_ssize_t i = 0; i < 3 * n_const; i++) {
        if (read_fixed(r, widths[i / 3], &v)) goto done;
        consts[i] = unzigzag(v);
    }
    const double ref_scale = M_PI / REF_MAX;
    for (Py_ssize_t i = 0, k = 0, a = 0; i < T; i++) {
        int kind = (int)(i / J), joint = (int)(i % J);
        if (kinds[i] == CONSTANT) {
            double *out = kind == ROTATION ? c->rot_base + 4 * joint
                        : kind == TRANSLATION ? c->trans_base + 3 * joint : c->scale_base + 3 * joint;
            constant_value(kind, consts + 3 * k++, steps[codes[i]], out);
        } else if (kinds[i] == ANIMATED) {
            Animated *t = c->animated + a++;
            t->kind = kind;
            t->joint = joint;
            t->code = codes[i];
            c->n_animated = (int)a;
            if (kind == ROTATION) {
                double h[3];
                for (int x = 0; x < 3; x++) {
                    if (read_fixed(r, 10, &v)) goto done;
                    h[x] = (double)unzigzag(v) * ref_scale / 2.0;
                }
                quat_exp(h, t->ref);
            }
        }
    }
    rc = 0;
done:
    free(kinds);
    free(codes);
    free(widths);
    free(consts);
    return rc;
}

/* --- chunks -------------------------------------------------------------------------------- */

/* What a chunk says of each animated track besides its samples. */
typedef struct {
    int *offsets, *orders, (*ks)[3], (*widths)[3];
} Fields;

static int fields_alloc(Fields *f, int A) {
    size_t n = A ? (size_t)A : 1;
    f->offsets = calloc(n, sizeof *f->offsets);
    f->orders = calloc(n, sizeof *f->orders);
    f->ks = calloc(n, sizeof *f->ks);
    f->widths = calloc(n, sizeof *f->widths);
    return f->offsets && f->orders && f->ks && f->widths ? 0 : -1;
}

static void fields_free(Fields *f) {
    free(f->offsets);
    free(f->orders);
    free(f->ks);
    free(f->widths);
}

/* Grid indices [A, 3, L] (component-major) and the fields of one chunk: the indices of
 * frames [r0, r1) are right, the others may be anything (a pose decodes the codes before it
 * that its prediction needs, and passes over the rest). */
static int read_chunk(Reader *r, const Clip *c, Py_ssize_t L, Py_ssize_t r0, Py_ssize_t r1, int64_t *idx,
                      Fields *f) {
    int A = c->n_animated;
    uint64_t v;
    int *offsets = f->offsets, *orders = f->orders, (*ks)[3] = f->ks, (*widths)[3] = f->widths;
    for (int t = 0; t < A; t++) {
        if (read_fixed(r, 4, &v)) return -1;
        offsets[t] = (int)v;
    }
    for (int t = 0; t < A; t++) {
        if (read_fixed(r, 2, &v)) return -1;
        orders[t] = (int)v;
    }
    for (int t = 0; t < A; t++) {
        if (orders[t] > 2 || (orders[t] > 0 && orders[t] >= L)) {
            r->error = "bad prediction order in a chunk";
            return -1;
        }
    }
    if (c->version == 1) {
        for (int t = 0; t < A; t++)
            for (int x = 0; x < 3; x++) {
                if (read_fixed(r, 5, &v)) return -1;
                ks[t][x] = (int)v;
            }
    } else {
        for (int t = 0; t < A; t++) {
            if (read_fixed(r, 5, &v)) return -1;
            ks[t][0] = (int)v;
        }
        int bad = 0;
        for (int t = 0; t < A; t++)
            for (int x = 1; x < 3; x++) {
                if (read_unary(r, &v)) return -1;
                int64_t k = ks[t][x - 1] + unzigzag(v);
                bad |= k < 0 || k > MAX_K;
                ks[t][x] = (int)(bad ? 0 : k);
            }
        if (bad) { r->error = "bad Rice parameter in a chunk"; return -1; }
    }
    for (int t = 0; t < A; t++)
        for (int x = 0; x < 3; x++) {
            if (read_fixed(r, 6, &v)) return -1;
            widths[t][x] = (int)v;
        }
    for (int t = 0; t < A; t++)
        for (int x = 0; x < 3; x++)
            for (int i = 0; i < orders[t]; i++) {
                if (read_fixed(r, widths[t][x], &v)) return -1;
                idx[((Py_ssize_t)t * 3 + x) * L + i] = unzigzag(v);
            }
    for (int t = 0; t < A; t++)
        for (int x = 0; x < 3; x++) {
            int64_t *e = idx + ((Py_ssize_t)t * 3 + x) * L;
            int k = ks[t][x], o = orders[t];
            /* the samples [o, r1) are needed (a prediction's whole history), [r0, r1) alone
             * when there is no prediction */
            Py_ssize_t lo = o ? o : r0, hi = r1 > o ? r1 : o;
            if (skip_rice(r, k, lo - o) || read_rice(r, k, e + lo, hi - lo) || skip_rice(r, k, L - hi))
                return -1;
            /* the residuals' cumulative sums (o of them, in one pass) */
            uint64_t s1 = 0, s2 = 0;
            if (o == 1)
                for (Py_ssize_t i = 0; i < hi; i++) e[i] = (int64_t)(s1 += (uint64_t)e[i]);
            else if (o == 2)
                for (Py_ssize_t i = 0; i < hi; i++) {
                    s1 += (uint64_t)e[i];
                    e[i] = (int64_t)(s2 += s1);
                }
        }
    return 0;
}

/* Rows [r0, r1) of a decoded chunk into rows from `out_row` on of the outputs. */
static void fill_rows(const Clip *c, const int64_t *idx, const int *offsets, const double *steps,
                      Py_ssize_t L, Py_ssize_t r0, Py_ssize_t r1, Py_ssize_t out_row,
                      double *rot, double *trans, double *scales) {
    Py_ssize_t J = c->n_joints;
    for (Py_ssize_t f = r0; f < r1; f++, out_row++) {
        double *ro = rot + out_row * J * 4, *tr = trans + out_row * J * 3;
        double *sc = scales ? scales + out_row * J * 3 : NULL;
        memcpy(ro, c->rot_base, J * 4 * sizeof(double));
        memcpy(tr, c->trans_base, J * 3 * sizeof(double));
        if (sc) memcpy(sc, c->scale_base, J * 3 * sizeof(double));
        for (int t = 0; t < c->n_animated; t++) {
            const Animated *a = c->animated + t;
            const int64_t *e = idx + (Py_ssize_t)t * 3 * L + f;
            double step = steps[a->code + offsets[t]];
            double v[3] = {(double)e[0] * step, (double)e[L] * step, (double)e[2 * L] * step};
            if (a->kind == ROTATION) {
                double h[3] = {v[0] / 2.0, v[1] / 2.0, v[2] / 2.0}, q[4];
                quat_exp(h, q);
                quat_mul(a->ref, q, ro + 4 * a->joint);
            } else if (a->kind == TRANSLATION) {
                memcpy(tr + 3 * a->joint, v, sizeof v);
            } else if (sc) {
                for (int x = 0; x < 3; x++) sc[3 * a->joint + x] = v[x] + 1.0;
            }
        }
    }
}

/* --- the encoder's inner loops -------------------------------------------------------------- */

static inline uint64_t zigzag(int64_t v) { return v >= 0 ? (uint64_t)v << 1 : (((uint64_t)-v) << 1) - 1; }

static inline int bit_length(uint64_t z) { return z ? 64 - __builtin_clzll(z) : 0; }

static inline int64_t rice_cost(const uint64_t *z, Py_ssize_t n, int k) {
    uint64_t sum = 0;
    for (Py_ssize_t i = 0; i < n; i++) sum += z[i] >> k;
    return (int64_t)n * (k + 1) + (int64_t)sum;
}

/* Fewest Rice bits of z[0..n) and the first k that gives them. The cost n (k + 1) +
 * sum(z >> k) is convex in k, so the walk starts near log2 of the mean and goes down while
 * the cost does not rise (ties: the first k), else up while it falls. */
static int64_t rice_best(const uint64_t *z, Py_ssize_t n, int *k_out) {
    uint64_t total = 0;
    for (Py_ssize_t i = 0; i < n; i++) total += z[i];
    int k = n ? (int)floor(log2((double)total / (double)n + 1.0)) - 1 : 0;
    k = k < 0 ? 0 : k > MAX_K ? MAX_K : k;
    int64_t cost = rice_cost(z, n, k);
    int64_t down = k > 0 ? rice_cost(z, n, k - 1) : INT64_MAX;
    if (down <= cost) {
        do { k--; cost = down; down = k > 0 ? rice_cost(z, n, k - 1) : INT64_MAX; } while (down <= cost);
    } else {
        int64_t up;
        while (k < MAX_K && (up = rice_cost(z, n, k + 1)) < cost) { k++; cost = up; }
    }
    *k_out = k;
    return cost;
}

typedef struct {
    int order, ks[3], widths[3];
} Plan;

/* The bits of one chunk's indices n[0..L) x 3 (rows of three) under the cheapest order (the
 * first such), as vbr_stream.plan counts them; its order, Rice parameters and head widths
 * in *plan when asked. */
static int64_t chunk_cost(const int64_t *n, Py_ssize_t L, uint64_t *z, Plan *plan) {
    int64_t best = INT64_MAX;
    for (int o = 0; o <= 2; o++) {
        if (o && o >= L) break;
        int64_t bits = 2 + 5 + 3 * 6;
        int ks[3], widths[3];
        for (int c = 0; c < 3; c++) {
            /* the o-th differences; the first o are heads (their width), the rest Rice-coded */
            uint64_t head_max = 0;
            for (Py_ssize_t i = 0; i < L; i++) {
                int64_t e = n[3 * i + c];
                if (o >= 1 && i >= 1) e -= n[3 * (i - 1) + c];
                if (o >= 2 && i >= 2) e -= n[3 * (i - 1) + c] - n[3 * (i - 2) + c];
                else if (o >= 2 && i == 1) e -= n[c];
                uint64_t zz = zigzag(e);
                if (i < o) { if (zz > head_max) head_max = zz; }
                else z[i - o] = zz;
            }
            widths[c] = bit_length(head_max);
            bits += (int64_t)o * widths[c] + rice_best(z, L - o, &ks[c]);
        }
        bits += (int64_t)zigzag(ks[1] - ks[0]) + 1 + (int64_t)zigzag(ks[2] - ks[1]) + 1;
        if (bits < best) {
            best = bits;
            if (plan) {
                plan->order = o;
                memcpy(plan->ks, ks, sizeof ks);
                memcpy(plan->widths, widths, sizeof widths);
            }
        }
    }
    return best;
}

static PyObject *chunk_bits(PyObject *self, PyObject *args) {
    Py_buffer nb, sb, lb;
    if (!PyArg_ParseTuple(args, "y*y*y*", &nb, &sb, &lb)) return NULL;
    PyObject *out = NULL;
    Py_ssize_t C = sb.len / (Py_ssize_t)sizeof(int64_t), F = nb.len / (3 * (Py_ssize_t)sizeof(int64_t));
    const int64_t *n = nb.buf, *starts = sb.buf, *lengths = lb.buf;
    uint64_t *z = NULL;
    Py_ssize_t longest = 1;
    if (lb.len != sb.len) { PyErr_SetString(PyExc_ValueError, "chunk_bits: one length a start"); goto done; }
    for (Py_ssize_t c = 0; c < C; c++) {
        if (starts[c] < 0 || lengths[c] < 1 || starts[c] + lengths[c] > F) {
            PyErr_SetString(PyExc_ValueError, "chunk_bits: a chunk outside the samples");
            goto done;
        }
        if (lengths[c] > longest) longest = lengths[c];
    }
    z = malloc(longest * sizeof *z);
    out = PyByteArray_FromStringAndSize(NULL, C * (Py_ssize_t)sizeof(int64_t));
    if (!z || !out) { Py_CLEAR(out); if (!PyErr_Occurred()) PyErr_NoMemory(); goto done; }
    int64_t *bits = (int64_t *)PyByteArray_AS_STRING(out);
    for (Py_ssize_t c = 0; c < C; c++) bits[c] = chunk_cost(n + 3 * starts[c], lengths[c], z, NULL);
done:
    free(z);
    PyBuffer_Release(&nb);
    PyBuffer_Release(&sb);
    PyBuffer_Release(&lb);
    return out;
}

/* ref * exp(n step / 2) of every sample (one step for all, or one a sample): the decoder's
 * rotations (fill_rows), for the encoder's trials. */
static PyObject *rebuild_rotations(PyObject *self, PyObject *args) {
    Py_buffer nb, sb, rb;
    if (!PyArg_ParseTuple(args, "y*y*y*", &nb, &sb, &rb)) return NULL;
    PyObject *out = NULL;
    Py_ssize_t F = nb.len / (3 * (Py_ssize_t)sizeof(int64_t));
    Py_ssize_t n_steps = sb.len / (Py_ssize_t)sizeof(double);
    if ((n_steps != F && n_steps != 1) || rb.len != 4 * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "rebuild_rotations: one step, or one a sample, and one reference");
        goto done;
    }
    out = PyByteArray_FromStringAndSize(NULL, F * 4 * (Py_ssize_t)sizeof(double));
    if (!out) goto done;
    const int64_t *n = nb.buf;
    const double *steps = sb.buf, *ref = rb.buf;
    double *q = (double *)PyByteArray_AS_STRING(out);
    for (Py_ssize_t f = 0; f < F; f++) {
        double step = steps[n_steps == 1 ? 0 : f], h[3], e[4];
        for (int x = 0; x < 3; x++) h[x] = (double)n[3 * f + x] * step / 2.0;
        quat_exp(h, e);
        quat_mul(ref, e, q + 4 * f);
    }
done:
    PyBuffer_Release(&nb);
    PyBuffer_Release(&sb);
    PyBuffer_Release(&rb);
    return out;
}

/* --- the encoder's error probe: one track's rigid move of its subtree (vbr_probe) ------------ */

/* Rows of the rotation matrix of a unit quaternion: a row vector v times it is v rotated
 * (vbr_probe._axes). */
static inline void quat_axes(const double *q, double m[3][3]) {
    double w = q[0], x = q[1], y = q[2], z = q[3];
    m[0][0] = 1.0 - 2.0 * (y * y + z * z);
    m[0][1] = 2.0 * (x * y + w * z);
    m[0][2] = 2.0 * (x * z - w * y);
    m[1][0] = 2.0 * (x * y - w * z);
    m[1][1] = 1.0 - 2.0 * (x * x + z * z);
    m[1][2] = 2.0 * (y * z + w * x);
    m[2][0] = 2.0 * (x * z + w * y);
    m[2][1] = 2.0 * (y * z - w * x);
    m[2][2] = 1.0 - 2.0 * (x * x + y * y);
}

typedef struct {
    Py_buffer b[16];
    int n;
} Buffers;

static void buffers_release(Buffers *B) {
    for (int i = 0; i < B->n; i++) PyBuffer_Release(&B->b[i]);
    B->n = 0;
}

/* A C-contiguous buffer of at least `bytes` bytes (writable if asked), or NULL with an error. */
static void *buffer_of(Buffers *B, PyObject *o, Py_ssize_t bytes, int writable, const char *what) {
    Py_buffer *b = &B->b[B->n];
    if (PyObject_GetBuffer(o, b, (writable ? PyBUF_WRITABLE : 0) | PyBUF_C_CONTIGUOUS)) return NULL;
    B->n++;
    if (b->len < bytes) {
        PyErr_Format(PyExc_ValueError, "probe: %s holds %zd bytes, expected %zd", what, b->len, bytes);
        return NULL;
    }
    return b->buf;
}

/* Largest vertex error (squared) of joint s on frame f with the move applied. */
static inline double moved_error2(const double *verts, const double *target, const double *p0,
                                  const double *p1, double m[3][3], Py_ssize_t at, double *out) {
    double worst = 0.0;
    for (int a = 0; a < 3; a++) {
        const double *v = verts + at + 3 * a, *g = target + at + 3 * a;
        double rel[3] = {v[0] - p0[0], v[1] - p0[1], v[2] - p0[2]}, e = 0.0;
        for (int k = 0; k < 3; k++) {
            double moved = rel[0] * m[0][k] + rel[1] * m[1][k] + rel[2] * m[2][k] + p1[k];
            if (out) out[3 * a + k] = moved;
            double d = moved - g[k];
            e += d * d;
        }
        if (e > worst) worst = e;
    }
    return worst;
}

/* rigid_trial(J, pos, rot, wscale|None, errors, reach, origin, verts, target, r, t, joint,
 *             parent, sub, frames|None, limit, starts|None) -> (err [F], d [F, 4], p0 [F, 3], p1 [F, 3])
 * The errors of joint's subtree `sub` (int64 joints) with its local rotation r [F, 4] and
 * translation t [F, 3]: vbr_probe.Probe._rigid_trial. Only verdicts are wanted, so a
 * measurement stops where one is known: frames None gives one verdict for every frame (the
 * riskiest frames measured first, the rest until one frame is over the limit); with frames
 * (sorted) and the chunks' first frames `starts`, one verdict a chunk (a chunk's frames
 * until one is over). A frame over the limit gets an error over the limit, not its own. */
static PyObject *rigid_trial(PyObject *self, PyObject *args) {
    Py_ssize_t J, joint, parent;
    PyObject *o[13];
    double limit;
    if (!PyArg_ParseTuple(args, "nOOOOOOOOOOnnOOdO", &J, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8], &o[9], &joint, &parent, &o[10], &o[11], &limit, &o[12]))
        return NULL;
    Buffers B = {.n = 0};
    PyObject *err_b = NULL, *d_b = NULL, *p0_b = NULL, *p1_b = NULL, *result = NULL;
    double *risk = NULL;
    Py_ssize_t *check = NULL;
    Py_ssize_t F = PyObject_Length(o[8]);     /* r: [F, 4] */
    if (F < 0) return NULL;
    const double *pos = buffer_of(&B, o[0], F * J * 3 * 8, 0, "pos");
    const double *rot = pos ? buffer_of(&B, o[1], F * J * 4 * 8, 0, "rot") : NULL;
    const double *wscale = rot && o[2] != Py_None ? buffer_of(&B, o[2], F * J * 3 * 8, 0, "wscale") : NULL;
    if (rot && o[2] != Py_None && !wscale) goto out;
    const double *errors = rot ? buffer_of(&B, o[3], F * J * 8, 0, "errors") : NULL;
    const double *reach = errors ? buffer_of(&B, o[4], F * J * 8, 0, "reach") : NULL;
    const double *origin = reach ? buffer_of(&B, o[5], F * J * 3 * 8, 0, "origin") : NULL;
    const double *verts = origin ? buffer_of(&B, o[6], F * J * 9 * 8, 0, "verts") : NULL;
    const double *target = verts ? buffer_of(&B, o[7], F * J * 9 * 8, 0, "target") : NULL;
    const double *r = target ? buffer_of(&B, o[8], F * 4 * 8, 0, "r") : NULL;
    const double *t = r ? buffer_of(&B, o[9], F * 3 * 8, 0, "t") : NULL;
    const int64_t *sub = t ? buffer_of(&B, o[10], 0, 0, "sub") : NULL;
    if (!sub) goto out;
    Py_ssize_t S = B.b[B.n - 1].len / 8, n_frames = F;
    const int64_t *frames = NULL;
    if (o[11] != Py_None) {
        if (!(frames = buffer_of(&B, o[11], 0, 0, "frames"))) goto out;
        n_frames = B.b[B.n - 1].len / 8;
    }
    const int64_t *starts = NULL;
    Py_ssize_t n_starts = 0;
    if (o[12] != Py_None) {
        if (!(starts = buffer_of(&B, o[12], 0, 0, "starts"))) goto out;
        n_starts = B.b[B.n - 1].len / 8;
    }
    if (joint < 0 || joint >= J || parent >= joint || S < 1) {
        PyErr_SetString(PyExc_ValueError, "probe: bad joint");
        goto out;
    }
    for (Py_ssize_t i = 0; i < S; i++)
        if (sub[i] < 0 || sub[i] >= J) { PyErr_SetString(PyExc_ValueError, "probe: bad subtree"); goto out; }
    for (Py_ssize_t i = 0; frames && i < n_frames; i++)
        if (frames[i] < 0 || frames[i] >= F) { PyErr_SetString(PyExc_ValueError, "probe: bad frame"); goto out; }
    err_b = PyByteArray_FromStringAndSize(NULL, F * 8);
    d_b = PyByteArray_FromStringAndSize(NULL, F * 4 * 8);
    p0_b = PyByteArray_FromStringAndSize(NULL, F * 3 * 8);
    p1_b = PyByteArray_FromStringAndSize(NULL, F * 3 * 8);
    risk = malloc((F ? F : 1) * sizeof *risk);
    check = malloc((F ? F : 1) * sizeof *check);
    if (!err_b || !d_b || !p0_b || !p1_b || !risk || !check) { if (!PyErr_Occurred()) PyErr_NoMemory(); goto out; }
    double *err = (double *)PyByteArray_AS_STRING(err_b), *d = (double *)PyByteArray_AS_STRING(d_b);
    double *p0 = (double *)PyByteArray_AS_STRING(p0_b), *p1 = (double *)PyByteArray_AS_STRING(p1_b);
    const double sure = limit * (1 - 1e-9);
    Py_ssize_t n_check = 0;
    for (Py_ssize_t f = 0; f < F; f++) {
        double r1[4], mp[3][3], tt[3] = {t[3 * f], t[3 * f + 1], t[3 * f + 2]};
        const double *rf = r + 4 * f;
        if (parent < 0) {
            memcpy(r1, rf, sizeof r1);
            memcpy(p1 + 3 * f, tt, sizeof tt);
        } else {
            const double *rp = rot + (f * J + parent) * 4, *pp = pos + (f * J + parent) * 3;
            if (wscale)
                for (int k = 0; k < 3; k++) tt[k] *= wscale[(f * J + parent) * 3 + k];
            quat_mul(rp, rf, r1);
            quat_axes(rp, mp);
            for (int k = 0; k < 3; k++) p1[3 * f + k] = pp[k] + (tt[0] * mp[0][k] + tt[1] * mp[1][k] + tt[2] * mp[2][k]);
        }
        const double *rj = rot + (f * J + joint) * 4;
        double cj[4] = {rj[0], -rj[1], -rj[2], -rj[3]};
        quat_mul(r1, cj, d + 4 * f);
        memcpy(p0 + 3 * f, pos + (f * J + joint) * 3, 3 * sizeof(double));
        err[f] = 0.0;
    }
    /* |new - target| <= |now - target| + how far the vertex moves (vbr_probe) */
    for (Py_ssize_t i = 0; i < n_frames; i++) {
        Py_ssize_t f = frames ? frames[i] : i;
        double now = 0.0;
        for (Py_ssize_t s = 0; s < S; s++) if (errors[f * J + sub[s]] > now) now = errors[f * J + sub[s]];
        const double *q = d + 4 * f, *a = p0 + 3 * f, *b = p1 + 3 * f, *g = origin + (f * J + joint) * 3;
        double off = sqrt((g[0] - a[0]) * (g[0] - a[0]) + (g[1] - a[1]) * (g[1] - a[1]) + (g[2] - a[2]) * (g[2] - a[2]));
        double far = reach[f * J + joint] + now + off;
        double chord = 2.0 * sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        double shift = sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
        risk[f] = now + (shift + chord * far);
        if (risk[f] > sure) check[n_check++] = f;
    }
    Py_ssize_t first = 0;
    if (!frames && n_check > 32) {
        /* most trials are refused, mostly on their riskiest frames: measure 8 of those first */
        for (; first < 8; first++) {
            Py_ssize_t top = first;
            for (Py_ssize_t i = first + 1; i < n_check; i++) if (risk[check[i]] > risk[check[top]]) top = i;
            Py_ssize_t tmp = check[first]; check[first] = check[top]; check[top] = tmp;
        }
    }
    const double limit2 = limit * limit;
    Py_ssize_t chunk = 0, over_chunk = -1;
    for (Py_ssize_t i = 0; i < n_check; i++) {
        Py_ssize_t f = check[i];
        if (starts) {                                   /* one verdict a chunk */
            while (chunk + 1 < n_starts && starts[chunk + 1] <= f) chunk++;
            if (chunk == over_chunk) continue;
        }
        double m[3][3], worst = 0.0;
        quat_axes(d + 4 * f, m);
        for (Py_ssize_t s = 0; s < S && worst <= limit2; s++) {
            double e = moved_error2(verts, target, p0 + 3 * f, p1 + 3 * f, m, (f * J + sub[s]) * 9, NULL);
            if (e > worst) worst = e;
        }
        err[f] = sqrt(worst);
        if (worst > limit2) {
            if (starts) over_chunk = chunk;
            else if (!frames && i >= first) break;      /* the verdict: refused */
        }
        if (first && i == first - 1) {
            int over = 0;
            for (Py_ssize_t k = 0; k < first; k++) over |= err[check[k]] > limit;
            if (over) break;
        }
    }
    result = PyTuple_Pack(4, err_b, d_b, p0_b, p1_b);
out:
    free(risk);
    free(check);
    Py_XDECREF(err_b);
    Py_XDECREF(d_b);
    Py_XDECREF(p0_b);
    Py_XDECREF(p1_b);
    buffers_release(&B);
    return result;
}

/* rigid_keep(J, verts, target, errors, pos, rot, d, p0, p1, sub, frames|None): the move of a
 * kept trial applied in place to the subtree's vertices, errors, positions and rotations. */
static PyObject *rigid_keep(PyObject *self, PyObject *args) {
    Py_ssize_t J;
    PyObject *o[10];
    if (!PyArg_ParseTuple(args, "nOOOOOOOOOO", &J, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6], &o[7],
                          &o[8], &o[9]))
        return NULL;
    Buffers B = {.n = 0};
    PyObject *result = NULL;
    Py_ssize_t F = PyObject_Length(o[5]);
    if (F < 0) return NULL;
    F /= 4 * 8;     /* d: the bytearray of F quaternions rigid_trial gave */
    double *verts = buffer_of(&B, o[0], F * J * 9 * 8, 1, "verts");
    const double *target = verts ? buffer_of(&B, o[1], F * J * 9 * 8, 0, "target") : NULL;
    double *errors = target ? buffer_of(&B, o[2], F * J * 8, 1, "errors") : NULL;
    double *pos = errors ? buffer_of(&B, o[3], F * J * 3 * 8, 1, "pos") : NULL;
    double *rot = pos ? buffer_of(&B, o[4], F * J * 4 * 8, 1, "rot") : NULL;
    const double *d = rot ? buffer_of(&B, o[5], F * 4 * 8, 0, "d") : NULL;
    const double *p0 = d ? buffer_of(&B, o[6], F * 3 * 8, 0, "p0") : NULL;
    const double *p1 = p0 ? buffer_of(&B, o[7], F * 3 * 8, 0, "p1") : NULL;
    const int64_t *sub = p1 ? buffer_of(&B, o[8], 0, 0, "sub") : NULL;
    if (!sub) goto out;
    Py_ssize_t S = B.b[B.n - 1].len / 8, n_frames = F;
    const int64_t *frames = NULL;
    if (o[9] != Py_None) {
        if (!(frames = buffer_of(&B, o[9], 0, 0, "frames"))) goto out;
        n_frames = B.b[B.n - 1].len / 8;
    }
    for (Py_ssize_t i = 0; i < S; i++)
        if (sub[i] < 0 || sub[i] >= J) { PyErr_SetString(PyExc_ValueError, "probe: bad subtree"); goto out; }
    for (Py_ssize_t i = 0; frames && i < n_frames; i++)
        if (frames[i] < 0 || frames[i] >= F) { PyErr_SetString(PyExc_ValueError, "probe: bad frame"); goto out; }
    for (Py_ssize_t i = 0; i < n_frames; i++) {
        Py_ssize_t f = frames ? frames[i] : i;
        double m[3][3];
        quat_axes(d + 4 * f, m);
        for (Py_ssize_t s = 0; s < S; s++) {
            Py_ssize_t js = f * J + sub[s];
            double moved[9], q[4];
            errors[js] = sqrt(moved_error2(verts, target, p0 + 3 * f, p1 + 3 * f, m, js * 9, moved));
            memcpy(verts + js * 9, moved, sizeof moved);
            double *x = pos + js * 3, rel[3] = {x[0] - p0[3 * f], x[1] - p0[3 * f + 1], x[2] - p0[3 * f + 2]};
            for (int k = 0; k < 3; k++) x[k] = rel[0] * m[0][k] + rel[1] * m[1][k] + rel[2] * m[2][k] + p1[3 * f + k];
            quat_mul(d + 4 * f, rot + js * 4, q);
            memcpy(rot + js * 4, q, sizeof q);
        }
    }
    result = Py_None;
    Py_INCREF(result);
out:
    buffers_release(&B);
    return result;
}

/* vertex_errors(F, J, pos, rot, wscale|None, shell, target) -> (verts [F, J, 3, 3], errors [F, J]):
 * vbr_probe.vertices and _joint_errors of a whole candidate (Probe.refresh). */
static PyObject *vertex_errors(PyObject *self, PyObject *args) {
    Py_ssize_t F, J;
    PyObject *o[5];
    if (!PyArg_ParseTuple(args, "nnOOOOO", &F, &J, &o[0], &o[1], &o[2], &o[3], &o[4])) return NULL;
    Buffers B = {.n = 0};
    PyObject *verts_b = NULL, *err_b = NULL, *result = NULL;
    if (F < 0 || J < 0) { PyErr_SetString(PyExc_ValueError, "probe: bad sizes"); return NULL; }
    const double *pos = buffer_of(&B, o[0], F * J * 3 * 8, 0, "pos");
    const double *rot = pos ? buffer_of(&B, o[1], F * J * 4 * 8, 0, "rot") : NULL;
    const double *wscale = rot && o[2] != Py_None ? buffer_of(&B, o[2], F * J * 3 * 8, 0, "wscale") : NULL;
    if (!rot || (o[2] != Py_None && !wscale)) goto out;
    const double *shell = buffer_of(&B, o[3], J * 8, 0, "shell");
    const double *target = shell ? buffer_of(&B, o[4], F * J * 9 * 8, 0, "target") : NULL;
    if (!target) goto out;
    verts_b = PyByteArray_FromStringAndSize(NULL, F * J * 9 * 8);
    err_b = PyByteArray_FromStringAndSize(NULL, F * J * 8);
    if (!verts_b || !err_b) goto out;
    double *verts = (double *)PyByteArray_AS_STRING(verts_b), *errors = (double *)PyByteArray_AS_STRING(err_b);
    for (Py_ssize_t i = 0; i < F * J; i++) {
        double m[3][3], worst = 0.0, sh = shell[i % J];
        quat_axes(rot + 4 * i, m);
        for (int a = 0; a < 3; a++) {
            double e = 0.0;
            for (int k = 0; k < 3; k++) {
                double arm = m[a][k] * sh;
                if (wscale) arm = arm * wscale[3 * i + a];
                double v = pos[3 * i + k] + arm, d = v - target[9 * i + 3 * a + k];
                verts[9 * i + 3 * a + k] = v;
                e += d * d;
            }
            if (e > worst) worst = e;
        }
        errors[i] = sqrt(worst);
    }
    result = PyTuple_Pack(2, verts_b, err_b);
out:
    Py_XDECREF(verts_b);
    Py_XDECREF(err_b);
    buffers_release(&B);
    return result;
}

/* --- the chunk writer ------------------------------------------------------------------------ */

typedef struct {
    uint8_t *bytes;
    Py_ssize_t bits, cap;        /* bits written, bytes allocated */
} BitBuf;

static int bitbuf_put(BitBuf *b, uint64_t v, int w) {
    if (w == 0) return 0;
    Py_ssize_t need = (b->bits + w + 7) / 8 + 8;
    if (need > b->cap) {
        Py_ssize_t cap = b->cap ? 2 * b->cap : 256;
        while (cap < need) cap *= 2;
        uint8_t *p = realloc(b->bytes, cap);
        if (!p) return -1;
        memset(p + b->cap, 0, cap - b->cap);
        b->bytes = p;
        b->cap = cap;
    }
    for (int i = w - 1; i >= 0; i--, b->bits++)
        if ((v >> i) & 1) b->bytes[b->bits >> 3] |= (uint8_t)(0x80 >> (b->bits & 7));
    return 0;
}

static int bitbuf_unary(BitBuf *b, uint64_t q) {
    for (; q >= 32; q -= 32)
        if (bitbuf_put(b, 0, 32)) return -1;
    return bitbuf_put(b, 1, (int)q + 1);
}

/* One chunk's bytes: the layout of vbr_stream.write_chunk (BitWriter: a varint of the unary
 * part's bits, the unary bits, then the fixed bits). */
static PyObject *chunk_bytes(const int64_t *const *tracks, int A, Py_ssize_t a, Py_ssize_t L,
                             const int64_t *offsets, int version, uint64_t *z) {
    BitBuf u = {0}, f = {0};
    PyObject *out = NULL;
    Plan *plans = calloc(A ? A : 1, sizeof *plans);
    int bad = !plans;
    for (int t = 0; t < A && !bad; t++) chunk_cost(tracks[t] + 3 * a, L, z, &plans[t]);
    for (int t = 0; t < A && !bad; t++) bad |= bitbuf_put(&f, (uint64_t)offsets[t], 4);
    for (int t = 0; t < A && !bad; t++) bad |= bitbuf_put(&f, (uint64_t)plans[t].order, 2);
    for (int t = 0; t < A && !bad; t++) {
        if (version == 1) {
            for (int c = 0; c < 3; c++) bad |= bitbuf_put(&f, (uint64_t)plans[t].ks[c], 5);
        } else {
            bad |= bitbuf_put(&f, (uint64_t)plans[t].ks[0], 5);
        }
    }
    for (int t = 0; t < A && !bad && version != 1; t++)
        for (int c = 1; c < 3; c++) bad |= bitbuf_unary(&u, zigzag(plans[t].ks[c] - plans[t].ks[c - 1]));
    for (int t = 0; t < A && !bad; t++)
        for (int c = 0; c < 3; c++) bad |= bitbuf_put(&f, (uint64_t)plans[t].widths[c], 6);
    /* heads, then the Rice codes: track by track, component by component */
    for (int pass = 0; pass < 2 && !bad; pass++)
        for (int t = 0; t < A && !bad; t++) {
            const int64_t *n = tracks[t] + 3 * a;
            int o = plans[t].order;
            for (int c = 0; c < 3 && !bad; c++)
                for (Py_ssize_t i = pass ? o : 0; i < (pass ? L : o) && !bad; i++) {
                    int64_t e = n[3 * i + c];
                    if (o >= 1 && i >= 1) e -= n[3 * (i - 1) + c];
                    if (o >= 2 && i >= 2) e -= n[3 * (i - 1) + c] - n[3 * (i - 2) + c];
                    else if (o >= 2 && i == 1) e -= n[c];
                    uint64_t zz = zigzag(e);
                    if (!pass) {
                        bad |= bitbuf_put(&f, zz, plans[t].widths[c]);
                    } else {
                        int k = plans[t].ks[c];
                        bad |= bitbuf_unary(&u, zz >> k) || bitbuf_put(&f, k ? zz & ((1ULL << k) - 1) : 0, k);
                    }
                }
        }
    if (bad) { PyErr_NoMemory(); goto done; }
    /* varint of the unary bits, then both parts packed together */
    uint8_t head[10];
    int nh = 0;
    uint64_t nu = (uint64_t)u.bits;
    do {
        uint8_t b = nu & 0x7F;
        nu >>= 7;
        head[nh++] = nu ? (b | 0x80) : b;
    } while (nu);
    Py_ssize_t total = u.bits + f.bits;
    out = PyBytes_FromStringAndSize(NULL, nh + (total + 7) / 8);
    if (!out) goto done;
    uint8_t *p = (uint8_t *)PyBytes_AS_STRING(out);
    memcpy(p, head, nh);
    p += nh;
    memset(p, 0, (total + 7) / 8);
    if (u.bits) memcpy(p, u.bytes, (u.bits + 7) / 8);
    for (Py_ssize_t i = 0; i < f.bits; i++) {          /* the fixed part after the unary bits */
        if (f.bytes[i >> 3] & (0x80 >> (i & 7))) {
            Py_ssize_t at = u.bits + i;
            p[at >> 3] |= (uint8_t)(0x80 >> (at & 7));
        }
    }
done:
    free(plans);
    free(u.bytes);
    free(f.bytes);
    return out;
}

/* write_chunks(indices, starts, lengths, offsets, version) -> [bytes]: every chunk of the
 * animated tracks' grid indices (a sequence of int64 [F, 3] buffers) with the chunks' grid
 * offsets (int64 [C, A]): vbr_stream.write_chunk of chunk_plans. */
static PyObject *write_chunks(PyObject *self, PyObject *args) {
    PyObject *seq_o, *o[3];
    int version;
    if (!PyArg_ParseTuple(args, "OOOOi", &seq_o, &o[0], &o[1], &o[2], &version)) return NULL;
    PyObject *seq = PySequence_Fast(seq_o, "indices must be a sequence"), *result = NULL;
    if (!seq) return NULL;
    Buffers B = {.n = 0};
    Py_ssize_t A = PySequence_Fast_GET_SIZE(seq);
    const int64_t **tracks = calloc(A ? A : 1, sizeof *tracks);
    Py_buffer *tb = calloc(A ? A : 1, sizeof *tb);
    uint64_t *z = NULL;
    Py_ssize_t got = 0, F = -1;
    if (!tracks || !tb) { PyErr_NoMemory(); goto out; }
    for (; got < A; got++) {
        if (PyObject_GetBuffer(PySequence_Fast_GET_ITEM(seq, got), &tb[got], PyBUF_C_CONTIGUOUS)) goto out;
        if (F >= 0 && tb[got].len != F * 24) { got++; PyErr_SetString(PyExc_ValueError, "write_chunks: tracks of unequal lengths"); goto out; }
        F = tb[got].len / 24;
        tracks[got] = tb[got].buf;
    }
    const int64_t *starts = buffer_of(&B, o[0], 0, 0, "starts");
    const int64_t *lengths = starts ? buffer_of(&B, o[1], 0, 0, "lengths") : NULL;
    const int64_t *offsets = lengths ? buffer_of(&B, o[2], 0, 0, "offsets") : NULL;
    if (!offsets) goto out;
    Py_ssize_t C = B.b[0].len / 8, longest = 1;
    if (B.b[1].len != B.b[0].len || B.b[2].len != C * A * 8) {
        PyErr_SetString(PyExc_ValueError, "write_chunks: one start, length and row of offsets a chunk");
        goto out;
    }
    for (Py_ssize_t c = 0; c < C; c++) {
        if (starts[c] < 0 || lengths[c] < 1 || (A && starts[c] + lengths[c] > F)) {
            PyErr_SetString(PyExc_ValueError, "write_chunks: a chunk outside the samples");
            goto out;
        }
        if (lengths[c] > longest) longest = lengths[c];
    }
    if (!(z = malloc(longest * sizeof *z))) { PyErr_NoMemory(); goto out; }
    PyObject *list = PyList_New(C);
    if (!list) goto out;
    for (Py_ssize_t c = 0; c < C; c++) {
        PyObject *b = chunk_bytes(tracks, (int)A, starts[c], lengths[c], offsets + c * A, version, z);
        if (!b) { Py_DECREF(list); goto out; }
        PyList_SET_ITEM(list, c, b);
    }
    result = list;
out:
    for (Py_ssize_t i = 0; i < got; i++) PyBuffer_Release(&tb[i]);
    free(tb);
    free(tracks);
    free(z);
    buffers_release(&B);
    Py_DECREF(seq);
    return result;
}

/* --- the Python entry ------------------------------------------------------------------------ */

static PyObject *fail(const char *message) {
    if (message) PyErr_SetString(PyExc_ValueError, message);
    return NULL;
}

/* A chunk's declared frames from the counts sequence (a negative one is refused). */
static Py_ssize_t chunk_frames(PyObject *count_seq, Py_ssize_t i) {
    Py_ssize_t L = PyLong_AsSsize_t(PySequence_Fast_GET_ITEM(count_seq, i));
    if (L < 0 && !PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "vbr decode: a negative frame count");
    return L;
}

/* Before anything is allocated: every Rice code past a track's (at most two) heads holds a
 * 1 bit, so a chunk of L frames holds at least 3 (L - 2) bits a track. */
static int check_chunk_bits(PyObject *chunk_seq, PyObject *count_seq, Py_ssize_t A, Py_ssize_t start,
                            Py_ssize_t stop) {
    Py_ssize_t n_chunks = PySequence_Fast_GET_SIZE(chunk_seq);
    for (Py_ssize_t i = 0, at = 0; i < n_chunks && at < stop && A; i++) {
        Py_ssize_t L = chunk_frames(count_seq, i);
        if (L < 0) return -1;
        if (at + L > start) {
            Py_ssize_t len = PyObject_Length(PySequence_Fast_GET_ITEM(chunk_seq, i));
            if (len < 0) return -1;
            if (L > 2 && 3 * A * (L - 2) > 8 * len) {
                PyErr_Format(PyExc_ValueError, "a chunk of %zd bytes cannot hold %zd frames of %zd "
                             "animated tracks", len, L, A);
                return -1;
            }
        }
        at += L;
    }
    return 0;
}

/* The work buffers of a decode: a chunk's grid indices and fields. */
typedef struct {
    int64_t *idx;
    Fields fields;
} Scratch;

/* Rows [r0, r1) of the chunk `data` of L frames into the outputs from row `out_row` on. */
static int decode_chunk(PyObject *data, Py_ssize_t L, Py_ssize_t r0, Py_ssize_t r1, Py_ssize_t out_row,
                        const Clip *clip, const double *steps, Scratch *w, double *rot, double *trans,
                        double *scales) {
    Py_ssize_t A = clip->n_animated;
    if (A) {
        int64_t *grown = realloc(w->idx, A * 3 * L * sizeof *w->idx);
        if (!grown) { PyErr_NoMemory(); return -1; }
        w->idx = grown;
        Py_buffer b;
        if (PyObject_GetBuffer(data, &b, PyBUF_SIMPLE)) return -1;
        Reader r;
        int bad = reader_init(&r, b.buf, b.len) || read_chunk(&r, clip, L, r0, r1, w->idx, &w->fields);
        PyBuffer_Release(&b);
        if (bad) { fail(r.error); return -1; }
    }
    fill_rows(clip, w->idx, w->fields.offsets, steps, L, r0, r1, out_row, rot, trans, scales);
    return 0;
}

static PyObject *new_rows(Py_ssize_t rows, Py_ssize_t J, int width) {
    return PyByteArray_FromStringAndSize(NULL, rows * J * width * (Py_ssize_t)sizeof(double));
}

static PyObject *decode(PyObject *self, PyObject *args) {
    Py_buffer clip_buf, steps_buf;
    int n_joints;
    PyObject *chunks, *counts;
    Py_ssize_t start, stop;
    if (!PyArg_ParseTuple(args, "y*iOOy*nn", &clip_buf, &n_joints, &chunks, &counts, &steps_buf,
                          &start, &stop))
        return NULL;
    PyObject *result = NULL, *rot_b = NULL, *trans_b = NULL, *scale_b = NULL;
    PyObject *chunk_seq = NULL, *count_seq = NULL;
    Clip clip;
    memset(&clip, 0, sizeof clip);
    Scratch w;
    memset(&w, 0, sizeof w);
    const double *steps = steps_buf.buf;
    Reader r;
    if (steps_buf.len != N_STEPS * (Py_ssize_t)sizeof(double) || n_joints < 0 || start < 0 || stop < start) {
        PyErr_SetString(PyExc_ValueError, "vbr decode: bad arguments");
        goto out;
    }
    if (reader_init(&r, clip_buf.buf, clip_buf.len)) { fail(r.error); goto out; }
    int rc = read_clip(&r, n_joints, steps, &clip);
    if (rc < 0) { fail(r.error); goto out; }
    if (rc > 0) {
        PyErr_Format(PyExc_ValueError, "vbr data version %d, this build reads versions 1, 2", clip.version);
        goto out;
    }
    chunk_seq = PySequence_Fast(chunks, "chunks must be a sequence");
    count_seq = chunk_seq ? PySequence_Fast(counts, "counts must be a sequence") : NULL;
    if (!count_seq) goto out;
    Py_ssize_t n_chunks = PySequence_Fast_GET_SIZE(chunk_seq);
    if (PySequence_Fast_GET_SIZE(count_seq) != n_chunks) {
        PyErr_SetString(PyExc_ValueError, "vbr decode: one frame count a chunk");
        goto out;
    }
    if (check_chunk_bits(chunk_seq, count_seq, clip.n_animated, start, stop)) goto out;
    Py_ssize_t rows = stop - start, J = n_joints;
    rot_b = new_rows(rows, J, 4);
    trans_b = new_rows(rows, J, 3);
    if (clip.has_scales) {
        scale_b = new_rows(rows, J, 3);
    } else {
        Py_INCREF(Py_None);
        scale_b = Py_None;
    }
    if (!rot_b || !trans_b || !scale_b) goto out;
    double *rot = (double *)PyByteArray_AS_STRING(rot_b), *trans = (double *)PyByteArray_AS_STRING(trans_b);
    double *scales = clip.has_scales ? (double *)PyByteArray_AS_STRING(scale_b) : NULL;
    if (fields_alloc(&w.fields, clip.n_animated)) { PyErr_NoMemory(); goto out; }
    Py_ssize_t at = 0, filled = 0;
    for (Py_ssize_t i = 0; i < n_chunks && at < stop; i++) {
        Py_ssize_t L = chunk_frames(count_seq, i);
        if (L < 0) goto out;
        Py_ssize_t r0 = start > at ? start - at : 0, r1 = stop - at < L ? stop - at : L;
        if (r0 < r1) {
            if (decode_chunk(PySequence_Fast_GET_ITEM(chunk_seq, i), L, r0, r1, at + r0 - start, &clip, steps,
                             &w, rot, trans, scales))
                goto out;
            filled += r1 - r0;
        }
        at += L;
    }
    if (filled != rows) {
        PyErr_Format(PyExc_ValueError, "vbr chunk: decoded %zd frames, expected %zd", filled, rows);
        goto out;
    }
    result = PyTuple_Pack(3, rot_b, trans_b, scale_b);
out:
    free(w.idx);
    fields_free(&w.fields);
    clip_free(&clip);
    Py_XDECREF(rot_b);
    Py_XDECREF(trans_b);
    Py_XDECREF(scale_b);
    Py_XDECREF(chunk_seq);
    Py_XDECREF(count_seq);
    PyBuffer_Release(&clip_buf);
    PyBuffer_Release(&steps_buf);
    return result;
}

static PyMethodDef methods[] = {
    {"decode", decode, METH_VARARGS,
     "decode(codec_data, n_joints, chunks, counts, steps, start, stop) -> (rotations, translations, "
     "scales or None) as float64 bytearrays"},
    {"chunk_bits", chunk_bits, METH_VARARGS,
     "chunk_bits(indices int64 [F, 3], starts int64 [C], lengths int64 [C]) -> int64 bytearray [C]: "
     "vbr_stream.chunk_bits"},
    {"rebuild_rotations", rebuild_rotations, METH_VARARGS,
     "rebuild_rotations(indices int64 [F, 3], steps float64 [F] or [1], reference float64 [4]) -> float64 "
     "bytearray [F, 4]: ref * exp(indices * step / 2)"},
    {"rigid_trial", rigid_trial, METH_VARARGS,
     "rigid_trial(J, pos, rot, wscale, errors, reach, origin, verts, target, r, t, joint, parent, sub, "
     "frames, limit, starts) -> (err, d, p0, p1): vbr_probe's trial of one rigid move"},
    {"rigid_keep", rigid_keep, METH_VARARGS,
     "rigid_keep(J, verts, target, errors, pos, rot, d, p0, p1, sub, frames): a kept move, in place"},
    {"vertex_errors", vertex_errors, METH_VARARGS,
     "vertex_errors(F, J, pos, rot, wscale, shell, target) -> (verts, errors): vbr_probe's refresh"},
    {"write_chunks", write_chunks, METH_VARARGS,
     "write_chunks(indices, starts, lengths, offsets, version) -> [bytes]: vbr_stream.write_chunks"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "mocapterm._vbr_speedups",
                                    "The vbr codec's decoder and encoder loops in C.", -1, methods};

PyMODINIT_FUNC PyInit__vbr_speedups(void) { return PyModule_Create(&module); }
