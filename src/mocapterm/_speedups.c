/* Optional accelerator: the innermost loops of mocapterm, in C.
 *
 * 1. parse_floats: whitespace-separated decimal numbers into doubles.
 *
 * The text formats (BVH motion blocks above all) are megabytes of numbers; numpy's
 * loadtxt spends ~60 ns a number, this spends ~5. mocapterm.textnum falls back to numpy
 * when this module is not built. Results are bit-identical to Python's float(): numbers
 * with at most 15 significant digits and a decimal exponent within 22 are computed
 * exactly (one correctly rounded multiply or divide of exact operands); anything else goes
 * through PyOS_string_to_double.
 *
 * parse_floats(buffer, start=0) -> (bytearray of float64, rows, columns, error_offset)
 *   rows: lines holding at least one number; columns: numbers on each of those lines, or
 *   -1 when lines differ; error_offset: byte offset of the first token that is not a
 *   number (the parse stops there), or -1.
 *
 * 2. parse_delimited(buffer, start, delimiter, columns) -> (bytearray of float64, rows, error_offset)
 *   Tables whose cells are split by one delimiter byte (tab, comma): every line that is
 *   not blank is a row of `columns` cells; an empty cell, and the cells missing at the end
 *   of a short row, are NaN; surplus empty cells at the end of a row are ignored.
 *   error_offset: the first cell that is not a number, or the first non-empty surplus cell.
 *
 * 3. forward_kinematics: world transforms of all joints for all frames (see below).
 *
 * 4. euler_channels: a BVH motion block into quaternions, translations and the Euler hint;
 *    bvh_frames: the same straight from the text, parsing and converting a line at a time.
 *
 * All have Python implementations that give the same results (tests compare them).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>
#include <math.h>

static const double POW10[23] = {
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11,
    1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* Separator bytes: space, \t, \n, \v, \f, \r. */
static unsigned char SPACE[256];

static inline int is_space(unsigned char c) { return SPACE[c]; }

#if defined(__GNUC__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/* Parse the number at p into *out; returns the end of the token, or NULL when the token
 * (up to the next separator) is not a number. One pass: scan and convert together.
 * bounded = 0 is for callers that know a separator byte lies ahead before `end` (every
 * scan below stops at one): it drops the bounds checks from the digit loops. */
static ALWAYS_INLINE const char *scan_token(const char *p, const char *end, int delim, double *out,
                                            const int bounded) {
#define MORE(s) (!bounded || (s) < end)
    const char *s = p;
    int neg = 0;
    if (*s == '-' || *s == '+') { neg = (*s == '-'); s++; }
    uint64_t mant = 0;
    const char *d = s;
    while (MORE(s) && (unsigned)(*s - '0') < 10) { mant = mant * 10 + (uint64_t)(*s - '0'); s++; }
    int ndig = (int)(s - d), frac = 0;
    if (MORE(s) && *s == '.') {
        s++;
        const char *f = s;
        while (MORE(s) && (unsigned)(*s - '0') < 10) { mant = mant * 10 + (uint64_t)(*s - '0'); s++; }
        frac = (int)(s - f);
        ndig += frac;
    }
    if (!ndig) return NULL;
    long exp10 = 0;
    if (MORE(s) && (*s == 'e' || *s == 'E')) {
        s++;
        int eneg = 0, edig = 0;
        if (MORE(s) && (*s == '-' || *s == '+')) { eneg = (*s == '-'); s++; }
        while (MORE(s) && (unsigned)(*s - '0') < 10) {
            if (exp10 < 100000) exp10 = exp10 * 10 + (*s - '0');
            edig++; s++;
        }
        if (!edig) return NULL;
        if (eneg) exp10 = -exp10;
    }
    if (MORE(s) && !is_space((unsigned char)*s) && (unsigned char)*s != delim) return NULL;
#undef MORE
    long e = exp10 - frac;
    /* At most 15 digits (leading zeros included) fit a double exactly, and so does 10^|e|
     * for |e| <= 22: one IEEE multiply or divide of exact operands is correctly rounded. */
    if (ndig <= 15 && e >= -22 && e <= 22) {
        double v = (double)mant;
        v = e >= 0 ? v * POW10[e] : v / POW10[-e];
        *out = neg ? -v : v;
        return s;
    }
    /* Rare: long mantissas or big exponents. Let Python round them correctly. */
    char small[64];
    Py_ssize_t n = s - p;
    char *tmp = n < (Py_ssize_t)sizeof(small) ? small : (char *)PyMem_Malloc((size_t)n + 1);
    if (!tmp) return NULL;
    memcpy(tmp, p, (size_t)n);
    tmp[n] = 0;
    char *stop = NULL;
    double v = PyOS_string_to_double(tmp, &stop, NULL);
    int ok = !(v == -1.0 && PyErr_Occurred()) && stop == tmp + n;
    PyErr_Clear();
    if (tmp != small) PyMem_Free(tmp);
    if (!ok) return NULL;
    *out = v;
    return s;
}

static const char *parse_token(const char *p, const char *end, int delim, double *out) {
    return scan_token(p, end, delim, out, 1);
}

/* The numbers of base[start:len) into out (room for (len - start) / 2 + 1 of them: a
 * number and a separator take two bytes); returns how many, with the rows, the columns
 * (-1 when lines differ) and the offset of the first bad token (-1 when none). */
static Py_ssize_t scan_floats(const char *base, Py_ssize_t start, Py_ssize_t len, double *out,
                              Py_ssize_t *rows_out, Py_ssize_t *cols_out, Py_ssize_t *error_out) {
    Py_ssize_t n = 0, rows = 0, cols = -2, line_tokens = 0, error = -1;
    const char *p = base + start, *end = base + len;
    /* Up to the last separator byte the digit loops need no bounds checks (a text file
     * ends with a newline: that is nearly all of it); the tail after it is read with them. */
    const char *last_sep = end - 1;
    while (last_sep >= p && !is_space((unsigned char)*last_sep)) last_sep--;
#define SCAN_LOOP(limit, bounded)                                                    \
    while (p < (limit)) {                                                            \
        unsigned char c = (unsigned char)*p;                                         \
        if (c == '\n') {                                                             \
            if (line_tokens) {                                                       \
                rows++;                                                              \
                if (cols == -2) cols = line_tokens; else if (cols != line_tokens) cols = -1; \
            }                                                                        \
            line_tokens = 0;                                                         \
            p++;                                                                     \
            continue;                                                                \
        }                                                                            \
        if (is_space(c)) { p++; continue; }                                          \
        const char *t = scan_token(p, end, -1, &out[n], bounded);                    \
        if (!t) { error = p - base; break; }                                         \
        p = t;                                                                       \
        n++;                                                                         \
        line_tokens++;                                                               \
    }
    SCAN_LOOP(last_sep, 0)
    if (error < 0) { SCAN_LOOP(end, 1) }
#undef SCAN_LOOP
    if (error < 0 && line_tokens) {
        rows++;
        if (cols == -2) cols = line_tokens; else if (cols != line_tokens) cols = -1;
    }
    *rows_out = rows;
    *cols_out = cols == -2 ? 0 : cols;
    *error_out = error;
    return n;
}

static PyObject *parse_floats(PyObject *self, PyObject *args) {
    Py_buffer buf;
    Py_ssize_t start = 0;
    if (!PyArg_ParseTuple(args, "y*|n", &buf, &start)) return NULL;
    if (start < 0 || start > buf.len) start = buf.len;
    Py_ssize_t cap = (buf.len - start) / 2 + 1;
    PyObject *arr = PyByteArray_FromStringAndSize(NULL, cap * (Py_ssize_t)sizeof(double));
    if (!arr) { PyBuffer_Release(&buf); return NULL; }
    Py_ssize_t rows, cols, error;
    Py_ssize_t n = scan_floats((const char *)buf.buf, start, buf.len,
                               (double *)PyByteArray_AS_STRING(arr), &rows, &cols, &error);
    PyBuffer_Release(&buf);
    if (PyByteArray_Resize(arr, n * (Py_ssize_t)sizeof(double)) != 0) { Py_DECREF(arr); return NULL; }
    return Py_BuildValue("(Nnnn)", arr, rows, cols, error);
}

/* parse_floats_into(buffer, start, out) -> (count, rows, columns, error_offset): the same
 * into a caller's float64 buffer of at least (len - start) / 2 + 1 items (numpy allocates
 * big arrays on huge pages; page faults on fresh memory cost as much as the parse). */
static PyObject *parse_floats_into(PyObject *self, PyObject *args) {
    Py_buffer buf, ob;
    Py_ssize_t start;
    PyObject *oo;
    if (!PyArg_ParseTuple(args, "y*nO", &buf, &start, &oo)) return NULL;
    if (start < 0 || start > buf.len) start = buf.len;
    if (PyObject_GetBuffer(oo, &ob, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) { PyBuffer_Release(&buf); return NULL; }
    if (ob.len / 8 < (buf.len - start) / 2 + 1) {
        PyBuffer_Release(&ob); PyBuffer_Release(&buf);
        PyErr_SetString(PyExc_ValueError, "out holds fewer than (len - start) / 2 + 1 numbers");
        return NULL;
    }
    Py_ssize_t rows, cols, error;
    Py_ssize_t n = scan_floats((const char *)buf.buf, start, buf.len, (double *)ob.buf, &rows, &cols, &error);
    PyBuffer_Release(&ob);
    PyBuffer_Release(&buf);
    return Py_BuildValue("(nnnn)", n, rows, cols, error);
}

/* One row of a delimited table into out[0..columns); returns the end of the line, or NULL
 * with *error set to the offending cell. */
static const char *parse_row(const char *p, const char *end, int delim, Py_ssize_t columns,
                             double *out, const char **error) {
    Py_ssize_t col = 0;
    for (;;) {
        while (p < end && *p != '\n' && *p != delim && is_space((unsigned char)*p)) p++;
        const char *cell = p;
        int empty = (p >= end || *p == '\n' || *p == delim);
        if (!empty) {
            if (col >= columns) { *error = cell; return NULL; }
            const char *t = parse_token(p, end, delim, &out[col]);
            if (!t) { *error = cell; return NULL; }
            p = t;
            while (p < end && *p != '\n' && *p != delim && is_space((unsigned char)*p)) p++;
            if (p < end && *p != '\n' && *p != delim) { *error = cell; return NULL; }
        } else if (col < columns) {
            out[col] = Py_NAN;
        }
        col++;
        if (p >= end || *p == '\n') break;
        p++;  /* the delimiter */
    }
    for (; col < columns; col++) out[col] = Py_NAN;
    return p;
}

static PyObject *parse_delimited(PyObject *self, PyObject *args) {
    Py_buffer buf;
    Py_ssize_t start = 0, columns = 0;
    int delim = '\t';
    if (!PyArg_ParseTuple(args, "y*nCn", &buf, &start, &delim, &columns)) return NULL;
    if (columns < 1 || delim == '\n' || delim > 255) {
        PyBuffer_Release(&buf);
        PyErr_SetString(PyExc_ValueError, "columns must be positive and the delimiter one byte other than newline");
        return NULL;
    }
    const char *base = (const char *)buf.buf, *end = base + buf.len;
    if (start < 0 || start > buf.len) start = buf.len;
    /* Rows are counted first so the output is allocated once. */
    Py_ssize_t lines = 1;
    for (const char *q = base + start; q < end; q++) lines += (*q == '\n');
    if (lines > PY_SSIZE_T_MAX / columns / (Py_ssize_t)sizeof(double)) {
        PyBuffer_Release(&buf);
        return PyErr_NoMemory();
    }
    PyObject *arr = PyByteArray_FromStringAndSize(NULL, lines * columns * (Py_ssize_t)sizeof(double));
    if (!arr) { PyBuffer_Release(&buf); return NULL; }
    double *out = (double *)PyByteArray_AS_STRING(arr);
    Py_ssize_t rows = 0, error = -1;
    const char *p = base + start;
    while (p < end) {
        const char *q = p;
        while (q < end && *q != '\n' && (is_space((unsigned char)*q) || *q == delim)) q++;
        if (q >= end || *q == '\n') { p = q + 1; continue; }   /* blank line, or only delimiters */
        const char *bad = NULL;
        const char *e = parse_row(p, end, delim, columns, out + rows * columns, &bad);
        if (!e) { error = bad - base; break; }
        rows++;
        p = e + 1;
    }
    PyBuffer_Release(&buf);
    if (PyByteArray_Resize(arr, rows * columns * (Py_ssize_t)sizeof(double)) != 0) { Py_DECREF(arr); return NULL; }
    return Py_BuildValue("(Nnn)", arr, rows, error);
}

/* forward_kinematics(parents, rotations, translations, scales_or_None, out_positions,
 *                    out_rotations): world transforms of every joint for every frame.
 * Buffers are C-contiguous float64: rotations [F, J, 4] (w, x, y, z), translations and
 * scales [F, J, 3]; parents int64 [J] with parents[j] < j. The outputs are filled in place.
 * Same maths as mocapterm.core.kinematics.forward_arrays (ACL's qvv scale convention). */
static int get_buf(PyObject *o, Py_buffer *b, int writable, Py_ssize_t items, const char *what) {
    if (PyObject_GetBuffer(o, b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0)) < 0)
        return -1;
    if (b->itemsize != 8 || b->len != items * 8) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd 8-byte items", what, items);
        PyBuffer_Release(b);
        return -1;
    }
    return 0;
}

static PyObject *forward_kinematics(PyObject *self, PyObject *args) {
    PyObject *po, *ro, *to, *so, *opo, *oro;
    Py_ssize_t frames;
    if (!PyArg_ParseTuple(args, "nOOOOOO", &frames, &po, &ro, &to, &so, &opo, &oro)) return NULL;
    Py_buffer pb, rb, tb, sb, opb, orb;
    if (PyObject_GetBuffer(po, &pb, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    Py_ssize_t J = pb.len / 8;
    const int64_t *par = (const int64_t *)pb.buf;
    for (Py_ssize_t j = 0; j < J; j++) {
        if (par[j] >= j || par[j] < -1) {
            PyBuffer_Release(&pb);
            PyErr_SetString(PyExc_ValueError, "parents must satisfy -1 <= parents[j] < j");
            return NULL;
        }
    }
    int have_scale = so != Py_None, ok = 0;
    Py_ssize_t n = frames * J;
    if (get_buf(ro, &rb, 0, n * 4, "rotations") < 0) goto r0;
    if (get_buf(to, &tb, 0, n * 3, "translations") < 0) goto r1;
    if (have_scale && get_buf(so, &sb, 0, n * 3, "scales") < 0) goto r2;
    if (get_buf(opo, &opb, 1, n * 3, "out_positions") < 0) goto r3;
    if (get_buf(oro, &orb, 1, n * 4, "out_rotations") < 0) goto r4;
    {
        const double *R = rb.buf, *T = tb.buf, *S = have_scale ? sb.buf : NULL;
        double *P = opb.buf, *Q = orb.buf;
        double *ws = have_scale ? PyMem_Malloc((size_t)J * 3 * sizeof(double)) : NULL;
        if (have_scale && !ws) { PyErr_NoMemory(); goto r5; }
        for (Py_ssize_t f = 0; f < frames; f++) {
            const double *r = R + f * J * 4, *t = T + f * J * 3, *s = S ? S + f * J * 3 : NULL;
            double *p = P + f * J * 3, *q = Q + f * J * 4;
            for (Py_ssize_t j = 0; j < J; j++) {
                const double *lr = r + 4 * j, *lt = t + 3 * j;
                double *wq = q + 4 * j, *wp = p + 3 * j;
                int64_t pj = par[j];
                if (pj < 0) {
                    wq[0] = lr[0]; wq[1] = lr[1]; wq[2] = lr[2]; wq[3] = lr[3];
                    wp[0] = lt[0]; wp[1] = lt[1]; wp[2] = lt[2];
                    if (ws) { ws[3*j] = s[3*j]; ws[3*j+1] = s[3*j+1]; ws[3*j+2] = s[3*j+2]; }
                    continue;
                }
                const double *pq = q + 4 * pj, *pp = p + 3 * pj;
                double vx = lt[0], vy = lt[1], vz = lt[2];
                if (ws) {
                    vx *= ws[3*pj]; vy *= ws[3*pj+1]; vz *= ws[3*pj+2];
                    ws[3*j] = ws[3*pj] * s[3*j]; ws[3*j+1] = ws[3*pj+1] * s[3*j+1]; ws[3*j+2] = ws[3*pj+2] * s[3*j+2];
                }
                double w = pq[0], x = pq[1], y = pq[2], z = pq[3];
                /* v' = v + w t + u x t, t = 2 u x v */
                double tx = 2.0 * (y * vz - z * vy), ty = 2.0 * (z * vx - x * vz), tz = 2.0 * (x * vy - y * vx);
                wp[0] = pp[0] + vx + w * tx + (y * tz - z * ty);
                wp[1] = pp[1] + vy + w * ty + (z * tx - x * tz);
                wp[2] = pp[2] + vz + w * tz + (x * ty - y * tx);
                double bw = lr[0], bx = lr[1], by = lr[2], bz = lr[3];
                wq[0] = w * bw - x * bx - y * by - z * bz;
                wq[1] = w * bx + x * bw + y * bz - z * by;
                wq[2] = w * by - x * bz + y * bw + z * bx;
                wq[3] = w * bz + x * by - y * bx + z * bw;
            }
        }
        PyMem_Free(ws);
        ok = 1;
    }
r5: PyBuffer_Release(&orb);
r4: PyBuffer_Release(&opb);
r3: if (have_scale) PyBuffer_Release(&sb);
r2: PyBuffer_Release(&tb);
r1: PyBuffer_Release(&rb);
r0: PyBuffer_Release(&pb);
    if (!ok) return NULL;
    Py_RETURN_NONE;
}

/* euler_channels(frames, columns, joints, values, rot_cols, axes, pos_cols, offsets,
 *                out_hint, out_rotations, out_translations): a BVH motion block [F, C]
 * (degrees) into a Motion's arrays in one pass: hint [F, J, 3] (radians, in each joint's
 * order), rotations [F, J, 4] (w, x, y, z) and translations [F, J, 3].
 * rot_cols [J, 3]: the column of each joint's k-th rotation angle, -1 where the axis is not
 * animated; axes [J, 3]: the joint's rotation order as axis numbers (X 0, Y 1, Z 2);
 * pos_cols [J, 3]: the columns of Xposition, Yposition, Zposition, -1 to keep offsets[j].
 * Same maths as mocapterm.core.quat.from_euler: R = R1 R2 R3 for the channels left to
 * right. cos and sin of the half angles come from one polynomial pass (no libm calls):
 * that pass is what costs on whole takes. */
#define PIO2_HI 1.57079632673412561417e+00   /* pi/2 in two parts (fdlibm's split) */
#define PIO2_LO 6.07710050650619224932e-11
#define ROUND_MAGIC 6755399441055744.0        /* 1.5 * 2^52: adding it rounds to an integer */

/* sin and cos of x[i] for |x[i]| < 2^20 (callers send larger angles to libm): reduce to
 * |r| <= pi/4 by quadrants, then Taylor series to r^17 and r^16 (truncation below 1e-18,
 * rounding an ulp or two). No branches and no libm calls, so the compiler vectorizes the
 * loop. NaN passes through as NaN (callers reject non-finite input before). */
#if defined(__GNUC__) && __GNUC__ >= 12 && !defined(__clang__) && defined(__x86_64__) && defined(__GLIBC__)
/* A second copy for CPUs with AVX2 and FMA, picked at load time (glibc's ifunc): four
 * lanes instead of SSE2's two, which takes 40% off the Euler pass on whole takes. */
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
static void sin_cos(const double *x, Py_ssize_t n, double *sn, double *cs) {
    for (Py_ssize_t i = 0; i < n; i++) {
        double k = (x[i] * 0.63661977236758134308 + ROUND_MAGIC) - ROUND_MAGIC;
        double r = (x[i] - k * PIO2_HI) - k * PIO2_LO;
        double r2 = r * r;
        double s = r + r * r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880
                   + r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0
                   + r2 * (1.0 / 355687428096000.0))))))));
        double c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320
                   + r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600.0 + r2 * (-1.0 / 87178291200.0
                   + r2 * (1.0 / 20922789888000.0))))))));
        /* The quadrant k mod 4 as m in -2..2, in doubles (integer lanes do not vectorize). */
        double m = k - 4.0 * ((k * 0.25 + ROUND_MAGIC) - ROUND_MAGIC);
        int odd = fabs(m) == 1.0, two = fabs(m) == 2.0;
        double a = odd ? c : s, b = odd ? s : c;           /* quadrants 1 and 3 swap them */
        sn[i] = (two || m == -1.0) ? -a : a;               /* sin < 0 in quadrants 2 and 3 */
        cs[i] = (two || m == 1.0) ? -b : b;                /* cos < 0 in quadrants 1 and 2 */
    }
}

static void sin_cos_libm(const double *x, Py_ssize_t n, double *sn, double *cs) {
    for (Py_ssize_t i = 0; i < n; i++) { sn[i] = sin(x[i]); cs[i] = cos(x[i]); }
}

/* What the Euler pass needs to know of the hierarchy: see euler_channels. */
typedef struct {
    Py_ssize_t J, C;
    const int64_t *rc, *ax, *pc;   /* [J, 3] each */
    const double *off;             /* [J, 3] */
    double *half, *S, *Cs;         /* work: [3 J] each */
} Layout;

/* One frame's row of C numbers (degrees) into its hint, rotations and translations. */
static void convert_frame(const Layout *L, const double *v, double *h, double *q, double *t) {
    const double DEG = 3.14159265358979323846 / 180.0;
    Py_ssize_t n = 3 * L->J;
    double big = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        double ang = L->rc[i] >= 0 ? v[L->rc[i]] * DEG : 0.0;
        h[i] = ang;
        L->half[i] = 0.5 * ang;
        big = fmax(big, fabs(ang));
        t[i] = L->pc[i] >= 0 ? v[L->pc[i]] : L->off[i];
    }
    if (big < 2097152.0) sin_cos(L->half, n, L->S, L->Cs);
    else sin_cos_libm(L->half, n, L->S, L->Cs);
    for (Py_ssize_t j = 0; j < L->J; j++) {
        const int64_t *a = L->ax + 3 * j;
        const double *s = L->S + 3 * j, *c = L->Cs + 3 * j;
        /* e = +1 for cyclic orders (XYZ, YZX, ZXY), -1 otherwise */
        double e = ((a[1] - a[0] + 3) % 3 == 1) ? 1.0 : -1.0;
        double c1c2 = c[0] * c[1], s1s2 = s[0] * s[1], s1c2 = s[0] * c[1], c1s2 = c[0] * s[1];
        double *o = q + 4 * j;
        o[0] = c1c2 * c[2] - e * s1s2 * s[2];
        o[1 + a[0]] = s1c2 * c[2] + e * c1s2 * s[2];
        o[1 + a[1]] = c1s2 * c[2] - e * s1c2 * s[2];
        o[1 + a[2]] = c1c2 * s[2] + e * s1s2 * c[2];
    }
}

/* The buffers shared by euler_channels and bvh_frames: the layout arrays [J, 3] and the
 * three outputs of `frames` frames. Returns 0, or -1 with an exception set. */
typedef struct { Py_buffer rc, ax, pc, off, h, r, t; int held; } LayoutBuffers;

static void release_layout(LayoutBuffers *B) {
    Py_buffer *all[7] = {&B->rc, &B->ax, &B->pc, &B->off, &B->h, &B->r, &B->t};
    for (int i = 0; i < B->held; i++) PyBuffer_Release(all[i]);
    B->held = 0;
}

static int get_layout(PyObject *const *objs, Py_ssize_t F, Py_ssize_t C, Py_ssize_t J,
                      LayoutBuffers *B, Layout *L) {
    Py_buffer *all[7] = {&B->rc, &B->ax, &B->pc, &B->off, &B->h, &B->r, &B->t};
    const Py_ssize_t items[7] = {J * 3, J * 3, J * 3, J * 3, F * J * 3, F * J * 4, F * J * 3};
    const char *names[7] = {"rot_cols", "axes", "pos_cols", "offsets", "out_hint", "out_rotations",
                            "out_translations"};
    B->held = 0;
    for (int i = 0; i < 7; i++) {
        if (get_buf(objs[i], all[i], i >= 4, items[i], names[i]) < 0) { release_layout(B); return -1; }
        B->held++;
    }
    const int64_t *rc = B->rc.buf, *ax = B->ax.buf, *pc = B->pc.buf;
    for (Py_ssize_t i = 0; i < J * 3; i++) {
        if (rc[i] < -1 || rc[i] >= C || pc[i] < -1 || pc[i] >= C || ax[i] < 0 || ax[i] > 2) {
            PyErr_SetString(PyExc_ValueError, "a column or axis index is out of range");
            release_layout(B);
            return -1;
        }
    }
    double *work = PyMem_Malloc((size_t)(J > 0 ? J : 1) * 9 * sizeof(double));
    if (!work) { release_layout(B); PyErr_NoMemory(); return -1; }
    *L = (Layout){J, C, rc, ax, pc, B->off.buf, work, work + 3 * J, work + 6 * J};
    return 0;
}

/* euler_channels(frames, columns, joints, values, rot_cols, axes, pos_cols, offsets,
 *                out_hint, out_rotations, out_translations): the motion block already
 * parsed into values [F, C]; see the comment above sin_cos for the arrays. */
static PyObject *euler_channels(PyObject *self, PyObject *args) {
    Py_ssize_t F, C, J;
    PyObject *vo, *objs[7];
    if (!PyArg_ParseTuple(args, "nnnOOOOOOOO", &F, &C, &J, &vo, &objs[0], &objs[1], &objs[2],
                          &objs[3], &objs[4], &objs[5], &objs[6]))
        return NULL;
    if (F < 0 || C < 0 || J < 0) {
        PyErr_SetString(PyExc_ValueError, "frames, columns and joints must be >= 0");
        return NULL;
    }
    Py_buffer vb;
    if (get_buf(vo, &vb, 0, F * C, "values") < 0) return NULL;
    LayoutBuffers B;
    Layout L;
    if (get_layout(objs, F, C, J, &B, &L) < 0) { PyBuffer_Release(&vb); return NULL; }
    const double *V = vb.buf;
    double *H = B.h.buf, *R = B.r.buf, *T = B.t.buf;
    for (Py_ssize_t f = 0; f < F; f++)
        convert_frame(&L, V + f * C, H + f * J * 3, R + f * J * 4, T + f * J * 3);
    PyMem_Free(L.half);
    release_layout(&B);
    PyBuffer_Release(&vb);
    Py_RETURN_NONE;
}

/* bvh_frames(buffer, start, max_frames, columns, joints, rot_cols, axes, pos_cols, offsets,
 *            out_hint, out_rotations, out_translations) -> frames, or -1
 * The single pass: parse the motion block a line at a time into a row of `columns` numbers
 * and convert it at once, so no [F, C] array is written and read back. Outputs hold
 * max_frames frames. Returns -1 (filling nothing the caller may use) for anything but a
 * clean block: a line without exactly `columns` numbers, a token that is not a number, a
 * non-finite value, more than max_frames rows. The caller then takes the two-pass path,
 * which reads what there is and says what is wrong. */
static PyObject *bvh_frames(PyObject *self, PyObject *args) {
    Py_buffer buf;
    Py_ssize_t start, F, C, J;
    PyObject *objs[7];
    if (!PyArg_ParseTuple(args, "y*nnnnOOOOOOO", &buf, &start, &F, &C, &J, &objs[0], &objs[1],
                          &objs[2], &objs[3], &objs[4], &objs[5], &objs[6]))
        return NULL;
    if (F < 0 || C < 1 || J < 0) {
        PyBuffer_Release(&buf);
        PyErr_SetString(PyExc_ValueError, "frames and joints must be >= 0, columns >= 1");
        return NULL;
    }
    LayoutBuffers B;
    Layout L;
    if (get_layout(objs, F, C, J, &B, &L) < 0) { PyBuffer_Release(&buf); return NULL; }
    double *row = PyMem_Malloc((size_t)C * sizeof(double));
    if (!row) { PyMem_Free(L.half); release_layout(&B); PyBuffer_Release(&buf); return PyErr_NoMemory(); }
    double *H = B.h.buf, *R = B.r.buf, *T = B.t.buf;
    const char *base = (const char *)buf.buf, *end = base + buf.len;
    const char *p = base + (start < 0 || start > buf.len ? buf.len : start);
    const char *last_sep = end - 1;   /* as in scan_floats: no bounds checks before it */
    while (last_sep >= p && !is_space((unsigned char)*last_sep)) last_sep--;
    Py_ssize_t rows = 0, col = 0;
    int clean = 1;
    for (;;) {
        if (p >= end || *p == '\n') {
            if (col) {
                if (col != C || rows >= F) { clean = 0; break; }
                convert_frame(&L, row, H + rows * J * 3, R + rows * J * 4, T + rows * J * 3);
                rows++;
                col = 0;
            }
            if (p >= end) break;
            p++;
            continue;
        }
        if (is_space((unsigned char)*p)) { p++; continue; }
        double x;
        const char *t = p < last_sep ? scan_token(p, end, -1, &x, 0) : scan_token(p, end, -1, &x, 1);
        if (!t || col >= C || !isfinite(x)) { clean = 0; break; }
        row[col++] = x;
        p = t;
    }
    PyMem_Free(row);
    PyMem_Free(L.half);
    release_layout(&B);
    PyBuffer_Release(&buf);
    return PyLong_FromSsize_t(clean ? rows : -1);
}

static PyMethodDef methods[] = {
    {"parse_floats", parse_floats, METH_VARARGS,
     "parse_floats(buffer, start=0) -> (bytearray of float64, rows, columns, error_offset)"},
    {"parse_floats_into", parse_floats_into, METH_VARARGS,
     "parse_floats_into(buffer, start, out) -> (count, rows, columns, error_offset)"},
    {"parse_delimited", parse_delimited, METH_VARARGS,
     "parse_delimited(buffer, start, delimiter, columns) -> (bytearray of float64, rows, error_offset)"},
    {"forward_kinematics", forward_kinematics, METH_VARARGS,
     "forward_kinematics(frames, parents, rotations, translations, scales, out_positions, out_rotations)"},
    {"bvh_frames", bvh_frames, METH_VARARGS,
     "bvh_frames(buffer, start, max_frames, columns, joints, rot_cols, axes, pos_cols, offsets, out_hint, out_rotations, out_translations) -> frames or -1"},
    {"euler_channels", euler_channels, METH_VARARGS,
     "euler_channels(frames, columns, joints, values, rot_cols, axes, pos_cols, offsets, out_hint, out_rotations, out_translations)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "mocapterm._speedups",
                                    "Optional C accelerator for number parsing.", -1, methods};

PyMODINIT_FUNC PyInit__speedups(void) {
    const char *sp = " \t\n\v\f\r";
    for (; *sp; sp++) SPACE[(unsigned char)*sp] = 1;
    return PyModule_Create(&module);
}
