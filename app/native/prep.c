/* Mesh preparation's face, edge and corner passes as compiled loops (app/native/kernels.py).

Each function computes what the NumPy code it stands in for computes, bit for bit: the same
IEEE double operations in the same order, with no fused multiply-add (built with
-ffp-contract=off), and no libm call but sqrt (docs/scale.md#compiled-passes). The one exception
is the signed volume, a sum whose order NumPy's einsum chooses: only its sign and a rounded
value are used (it is summed in blocks of faces, the same blocks for any thread count).

Each pass runs on `threads` threads (created and joined within the call: no pool survives
it, so a process may fork afterwards). Work is split so that the result does not depend on
the thread count: faces or pairs are split into ranges where each item's result is its own,
and sums into a vertex are split by vertex range, each thread adding its vertices' corners
in corner order. No function allocates memory (the threads aside); the caller hands in
every array, C-contiguous, with the sizes named; indices have been validated
(0 <= index < vertex count), and 3 * face_count < 2^31. */

#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.141592653589793
/* A function built twice, for any x86-64 and for one with AVX2, the one run picked when the
   library loads; elsewhere built once. */
#if defined(__x86_64__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define CLONED __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef CLONED
#define CLONED
#endif
#define MAX_THREADS 16
#define VOLUME_BLOCK 1024 /* faces per partial sum of the signed volume */
#define STRIP 256 /* faces whose edge products are gathered before their divisions */
/* Pairs ahead whose faces' normals and corners are fetched while this one is tested: they lie
   scattered through memory, and the crease pass waits on those fetches (measured: 0.29 ->
   0.20 s at 5.2M faces on 2 threads; the same prefetch bought nothing in the normals' pass) */
#define AHEAD 8

/* ---- threads ---------------------------------------------------------------------------- */

typedef void (*work_fn)(void *context, int thread, int threads);
typedef struct {
    work_fn work;
    void *context;
    int thread, threads;
} job_t;

static void *run_job(void *argument) {
    job_t *job = argument;
    job->work(job->context, job->thread, job->threads);
    return NULL;
}

/* The threads a pass runs on: 1 .. MAX_THREADS. */
static inline int thread_count(int threads) {
    return threads < 1 ? 1 : threads > MAX_THREADS ? MAX_THREADS : threads;
}

/* work(context, t, n) for t = 0..n-1, t = 0 on the calling thread; a thread that cannot be
   started runs on the calling thread afterwards (the same result, later). */
static void in_parallel(int threads, work_fn work, void *context) {
    threads = thread_count(threads);
    pthread_t handles[MAX_THREADS];
    job_t jobs[MAX_THREADS];
    int started[MAX_THREADS] = {0};
    for (int t = 1; t < threads; t++) {
        jobs[t] = (job_t){work, context, t, threads};
        started[t] = pthread_create(&handles[t], NULL, run_job, &jobs[t]) == 0;
    }
    work(context, 0, threads);
    for (int t = 1; t < threads; t++) {
        if (started[t]) pthread_join(handles[t], NULL);
        else work(context, t, threads);
    }
}

/* The sum of the threads' counts (unused threads' entries are zero). */
static int64_t summed(const int64_t per_thread[MAX_THREADS]) {
    int64_t total = 0;
    for (int t = 0; t < MAX_THREADS; t++) total += per_thread[t];
    return total;
}

/* The t-th of n near-equal parts of 0..count. */
static inline int64_t part(int64_t count, int t, int n) { return count * t / n; }

static inline int32_t next_corner(int64_t corner) {
    return (int32_t)(corner % 3 == 2 ? corner - 2 : corner + 1);
}

/* The edge vectors of face f: a = p1 - p0, b = p2 - p0, from (V, 3) rows, and c = a x b;
   EDGES adds its length, summed as np.einsum("ij,ij->i") sums three products:
   (x^2 + z^2) + y^2. */
#define EDGE_PRODUCTS(pos, faces, f)                                                  \
    const double *p0 = pos + 3 * (int64_t)faces[3 * (f)];                             \
    const double *p1 = pos + 3 * (int64_t)faces[3 * (f) + 1];                         \
    const double *p2 = pos + 3 * (int64_t)faces[3 * (f) + 2];                         \
    double ax = p1[0] - p0[0], ay = p1[1] - p0[1], az = p1[2] - p0[2];                \
    double bx = p2[0] - p0[0], by = p2[1] - p0[1], bz = p2[2] - p0[2];                \
    double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx
#define EDGES(pos, faces, f)                                                          \
    EDGE_PRODUCTS(pos, faces, f);                                                     \
    double length = sqrt((cx * cx + cz * cz) + cy * cy)

/* ---- corner angles ----------------------------------------------------------------------- */

/* Cephes' arctangent: atan(u) = u + u z P(z) / Q(z), z = u^2, |u| <= 0.66 (a 4/5 rational). */
static const double ATAN_P[5] = {-8.750608600031904122785e-1, -1.615753718733365076637e1,
                                 -7.500855792314704667340e1, -1.228866684490136173410e2,
                                 -6.485021904942025371773e1};
static const double ATAN_Q[5] = {2.485846490142306297962e1, 1.650270098316988542046e2,
                                 4.328810604912902668951e2, 4.853903996359136964868e2,
                                 1.945506571482613964425e2};
#define MOREBITS 6.123233995736765886130e-17 /* pi / 2 - (the double nearest pi / 2) */

/* atan(t) for 0 <= t <= 1, as normals._atan_unit: above 0.66 through atan((t - 1) / (1 + t)),
   the choice made with a 0/1 factor, as NumPy's whole-array code makes it. */
static inline double atan_unit(double t) {
    double k = t > 0.66 ? 1.0 : 0.0;
    double u = (t - k) / (1.0 + k * t);  /* t itself where k = 0 */
    double z = u * u;
    double p = ATAN_P[0], q = z + ATAN_Q[0];
    for (int i = 1; i < 5; i++) {
        p = p * z + ATAN_P[i];
        q = q * z + ATAN_Q[i];
    }
    double r = u * (z * p / q) + u;
    return k * (PI / 4) + (r + k * (0.5 * MOREBITS));
}

/* atan2(y, x) for y >= 0, as normals.corner_angle: within 2 ulp of libm's. */
static inline double corner_angle(double y, double x) {
    double ax = fabs(x);
    double lo = ax < y ? ax : y, hi = ax < y ? y : ax;
    double a = atan_unit(lo / (hi > 0 ? hi : 1.0));
    /* wide: within pi/4 of 0 or of pi; forward: the sign bit clear (copysign, not signbit,
       which the compiler cannot run on vector registers) */
    int wide = ax >= y, forward = copysign(1.0, x) > 0;
    double base = wide ? (forward ? 0.0 : PI) : PI / 2;
    double extra = wide ? (forward ? 0.0 : 2 * MOREBITS) : MOREBITS;
    return base + (extra + (wide == forward ? a : -a));
}

/* ---- validation: zero-area faces --------------------------------------------------------- */

typedef struct {
    const double *pos;
    const int32_t *faces;
    int64_t face_count;
    double sine;
    uint8_t *solid, *used;
    int64_t count[MAX_THREADS];
} solid_t;

static void solid_part(void *context, int t, int n) {
    solid_t *c = context;
    int64_t count = 0;
    for (int64_t f = part(c->face_count, t, n); f < part(c->face_count, t + 1, n); f++) {
        EDGES(c->pos, c->faces, f);
        double aa = ax * ax + ay * ay + az * az, bb = bx * bx + by * by + bz * bz;
        int keep = (length > c->sine * sqrt(aa * bb)) & (length > 0);
        c->solid[f] = (uint8_t)keep;
        if (keep) {
            for (int k = 0; k < 3; k++)  /* every thread stores the same 1: no order matters */
                __atomic_store_n(&c->used[c->faces[3 * f + k]], 1, __ATOMIC_RELAXED);
            count++;
        }
    }
    c->count[t] = count;
}

/* Faces whose area is non-zero beyond rounding: |a x b| > sine |a| |b| and |a x b| > 0.
   Writes solid[f] (0 or 1) and used[v] = 1 for the vertices of solid faces (used: zero on
   entry); returns the count of solid faces. */
int64_t sl_solid_faces(const double *pos, const int32_t *faces, int64_t face_count,
                       double sine, uint8_t *solid, uint8_t *used, int threads) {
    solid_t c = {pos, faces, face_count, sine, solid, used, {0}};
    in_parallel(threads, solid_part, &c);
    return summed(c.count);
}

/* ---- normals: unit face normals and weighted sums per vertex ----------------------------- */

typedef struct {
    const double *pos;
    const int32_t *faces;
    int64_t face_count, vertex_count;
    int weighting;
    float *normals;  /* (F, 3): the unit face normals rounded to float32 */
    double *chunk_normals, *sums, *weights, *volumes;  /* chunk_normals: the chunk's own */
    const double *center;
    int64_t chunk, size;  /* the faces chunk .. chunk + size of this step */
    int64_t bound[MAX_THREADS + 1];  /* thread t adds the chunk's corners at vertices
                                        bound[t] .. bound[t + 1] - 1 */
} sums_t;

/* A strip's face lengths, unit normals and corner weights from its edge products (cross c,
   a.a, a.b), face after face with no branch, so that the compiler runs several faces at once
   in vector registers: the same IEEE operations on each, so the same bits (and on a machine
   with AVX2, a clone with wider registers). */
CLONED static void strip_units(int64_t count, int weighting, const double *cx,
                               const double *cy, const double *cz, const double *aa,
                               const double *ab, double *length, double *normal,
                               float *rounded, double *w) {
    for (int64_t i = 0; i < count; i++) {
        length[i] = sqrt((cx[i] * cx[i] + cz[i] * cz[i]) + cy[i] * cy[i]);
        double divisor = length[i] > 0 ? length[i] : 1.0;
        double x = cx[i] / divisor, y = cy[i] / divisor, z = cz[i] / divisor;
        normal[3 * i] = x;
        normal[3 * i + 1] = y;
        normal[3 * i + 2] = z;
        rounded[3 * i] = (float)x;
        rounded[3 * i + 1] = (float)y;
        rounded[3 * i + 2] = (float)z;
    }
    if (weighting == 0) {  /* the corner angles, as normals._corner_angles */
        for (int64_t i = 0; i < count; i++) {
            double w0 = corner_angle(length[i], ab[i]);
            double w1 = corner_angle(length[i], aa[i] - ab[i]);
            double w2 = PI - w0 - w1;
            w[3 * i] = w0;
            w[3 * i + 1] = w1;
            w[3 * i + 2] = w2 >= 0.0 ? w2 : 0.0;  /* np.maximum(x, 0.0); x is never NaN */
        }
    } else {
        for (int64_t i = 0; i < count; i++)
            w[3 * i] = w[3 * i + 1] = w[3 * i + 2] = weighting == 1 ? length[i] / 2 : 1.0;
    }
}

/* A thread's share of the chunk's faces (whole blocks of VOLUME_BLOCK): unit normals, corner
   weights, and each block's volume sum; strip by strip, the edge products first. */
static void faces_part(void *context, int t, int n) {
    sums_t *c = context;
    int64_t blocks = (c->size + VOLUME_BLOCK - 1) / VOLUME_BLOCK;
    int64_t low = c->chunk + VOLUME_BLOCK * part(blocks, t, n);
    int64_t high = c->chunk + VOLUME_BLOCK * part(blocks, t + 1, n);
    if (high > c->chunk + c->size) high = c->chunk + c->size;
    double volume = 0.0;
    double sx[STRIP], sy[STRIP], sz[STRIP], saa[STRIP], sab[STRIP], slength[STRIP];
    for (int64_t strip = low; strip < high; strip += STRIP) {
        int64_t count = high - strip < STRIP ? high - strip : STRIP;
        for (int64_t i = 0; i < count; i++) {
            int64_t f = strip + i;
            EDGE_PRODUCTS(c->pos, c->faces, f);
            if (c->center) {
                volume += (p0[0] - c->center[0]) * cx + (p0[1] - c->center[1]) * cy
                          + (p0[2] - c->center[2]) * cz;
                if ((f + 1) % VOLUME_BLOCK == 0 || f + 1 == high) {
                    c->volumes[f / VOLUME_BLOCK] = volume;
                    volume = 0.0;
                }
            }
            sx[i] = cx;
            sy[i] = cy;
            sz[i] = cz;
            saa[i] = ax * ax + ay * ay + az * az;
            sab[i] = ax * bx + ay * by + az * bz;
        }
        strip_units(count, c->weighting, sx, sy, sz, saa, sab, slength,
                    c->chunk_normals + 3 * (strip - c->chunk), c->normals + 3 * strip,
                    c->weights + 3 * (strip - c->chunk));
    }
}

/* A thread's vertices' sums set to zero (each thread its own range). */
static void zero_part(void *context, int t, int n) {
    sums_t *c = context;
    int64_t low = part(c->vertex_count, t, n), high = part(c->vertex_count, t + 1, n);
    memset(c->sums + 4 * low, 0, sizeof(double) * 4 * (size_t)(high - low));
}

/* A thread's vertices: the chunk's corners at them added in corner order. */
static void corners_part(void *context, int t, int n) {
    sums_t *c = context;
    int64_t low = c->bound[t], high = c->bound[t + 1];
    (void)n;
    for (int64_t corner = 3 * c->chunk; corner < 3 * (c->chunk + c->size); corner++) {
        int64_t v = c->faces[corner];
        if (v < low || v >= high) continue;
        const double *normal = c->chunk_normals + 3 * (corner / 3 - c->chunk);
        double w = c->weights[corner - 3 * c->chunk], *sum = c->sums + 4 * v;
        sum[0] += w * normal[0];
        sum[1] += w * normal[1];
        sum[2] += w * normal[2];
        sum[3] += w;
    }
}

#define SAMPLES 64 /* corners sampled per thread to split a chunk's vertices */

/* The chunk's vertices split between the threads at quantiles of its sampled corners, so that
   each thread adds about as many corners whatever the numbering: a file numbered in first use
   puts nearly all of a chunk's corners in a narrow range of vertices, which a split of all
   the vertices would give to one thread. Any split gives the same sums (each vertex's
   corners are added by one thread, in corner order). */
static void split_chunk(sums_t *c, int n) {
    int64_t samples[SAMPLES * MAX_THREADS], count = SAMPLES * n, corners = 3 * c->size;
    for (int64_t i = 0; i < count; i++) {  /* insertion sort of the samples: few */
        int64_t v = c->faces[3 * c->chunk + corners * i / count], j = i - 1;
        for (; j >= 0 && samples[j] > v; j--) samples[j + 1] = samples[j];
        samples[j + 1] = v;
    }
    c->bound[0] = 0;
    for (int t = 1; t < n; t++) c->bound[t] = samples[count * t / n];
    c->bound[n] = c->vertex_count;
}

/* The normals' face pass: unit face normals, and each corner's weighted face normal added
   into its vertex's sums and its weight into the vertex's total, in corner order: sums are
   (V, 4) rows (x, y, z, total), set to zero here (by the threads, each its own vertices),
   so that one corner touches one cache line. weighting: 0 angle, 1 area, 2 uniform. Chunk
   by chunk of `chunk` faces, the threads compute the faces (their unit normals into
   `chunk_normals` and their corner weights into `weights`, 3 * chunk each), then add the
   corners. The sums use the float64 normals; `normals` ((F, 3) rows) keeps them rounded to
   float32, which is all the crease test needs away from its limit (see `joins`): half the
   memory of a mesh's face normals. With center non-NULL the signed volume's sum
   (p0 - c) . (a x b) is returned through volume: summed block by block of VOLUME_BLOCK
   faces into `volumes` (one per block), then the blocks in order, so that it too is the
   same for any thread count (the chunk is rounded up to whole blocks). */
void sl_vertex_sums(const double *pos, const int32_t *faces, int64_t face_count,
                    int64_t vertex_count, int weighting, float *normals,
                    double *chunk_normals, double *sums, double *weights, int64_t chunk,
                    double *volumes, const double *center, double *volume, int threads) {
    sums_t c = {pos, faces, face_count, vertex_count, weighting, normals, chunk_normals, sums,
                weights, volumes, center, 0, 0};
    threads = thread_count(threads);
    chunk = (chunk + VOLUME_BLOCK - 1) / VOLUME_BLOCK * VOLUME_BLOCK;
    in_parallel(threads, zero_part, &c);
    for (c.chunk = 0; c.chunk < face_count; c.chunk += chunk) {
        c.size = face_count - c.chunk < chunk ? face_count - c.chunk : chunk;
        in_parallel(threads, faces_part, &c);
        split_chunk(&c, threads);
        in_parallel(threads, corners_part, &c);
    }
    if (center) {
        double total = 0.0;
        for (int64_t b = 0; b < (face_count + VOLUME_BLOCK - 1) / VOLUME_BLOCK; b++)
            total += volumes[b];
        *volume = total;
    }
}

/* ---- edge pairs -------------------------------------------------------------------------- */

typedef struct {
    const int32_t *faces;
    int64_t face_count, vertex_count;
    int32_t *counts;  /* (threads, V + 1): thread t's edges per smaller vertex, then offsets */
    int64_t *bucket;
    int32_t *first, *second;  /* the pairs; or, where these are NULL, */
    int32_t *successor;       /* the rotation across them, written in place of pairs */
    int64_t pairs[MAX_THREADS], out[MAX_THREADS];
    int32_t twice[MAX_THREADS];
} pairs_t;

static inline int32_t edge_end(const int32_t *faces, int64_t e) {
    return faces[e % 3 == 2 ? e - 2 : e + 1];
}

static void count_part(void *context, int t, int n) {
    pairs_t *c = context;
    int32_t *count = c->counts + (int64_t)t * (c->vertex_count + 1);
    memset(count, 0, sizeof(int32_t) * (size_t)(c->vertex_count + 1));
    for (int64_t e = 3 * part(c->face_count, t, n); e < 3 * part(c->face_count, t + 1, n);
         e++) {
        int32_t a = c->faces[e], b = edge_end(c->faces, e);
        count[a < b ? a : b]++;
    }
}

static void fill_part(void *context, int t, int n) {
    pairs_t *c = context;
    int32_t *offset = c->counts + (int64_t)t * (c->vertex_count + 1);
    for (int64_t e = 3 * part(c->face_count, t, n); e < 3 * part(c->face_count, t + 1, n);
         e++) {
        int32_t a = c->faces[e], b = edge_end(c->faces, e);
        int32_t small = a < b ? a : b, large = a < b ? b : a;
        /* bits 63..32: the larger vertex; bit 31: a > b (runs backward); 30..0: the id */
        c->bucket[offset[small]++] = ((int64_t)large << 32) | ((int64_t)(a > b) << 31) | e;
    }
}

static int compare_keys(const void *x, const void *y) {
    int64_t a = *(const int64_t *)x, b = *(const int64_t *)y;
    return (a > b) - (a < b);
}

static void match_part(void *context, int t, int n) {
    pairs_t *c = context;
    /* the last thread's offsets are each bucket's end; bucket v starts where v - 1 ends */
    const int32_t *end = c->counts + (int64_t)(n - 1) * (c->vertex_count + 1);
    int64_t low = part(c->vertex_count, t, n), high = part(c->vertex_count, t + 1, n);
    int64_t start = low == 0 ? 0 : end[low - 1];
    int64_t out = start / 2, pairs = 0;  /* each pair takes two entries of the buckets before */
    int32_t twice = 1;
    c->out[t] = out;
    for (int64_t v = low; v < high; v++) {
        int64_t *keys = c->bucket + start, size = end[v] - start;
        if (size > 16) {
            qsort(keys, (size_t)size, sizeof(int64_t), compare_keys);
        } else {
            for (int64_t i = 1; i < size; i++) {  /* insertion sort: buckets are short */
                int64_t key = keys[i], j = i - 1;
                for (; j >= 0 && keys[j] > key; j--) keys[j + 1] = keys[j];
                keys[j + 1] = key;
            }
        }
        for (int64_t i = 0; i < size;) {  /* runs of one larger vertex: one undirected edge */
            int64_t j = i + 1;
            while (j < size && (keys[j] >> 32) == (keys[i] >> 32)) j++;
            if (j - i == 2 && ((keys[i] >> 31) & 1) != ((keys[i + 1] >> 31) & 1)) {
                int32_t e1 = (int32_t)(keys[i] & 0x7fffffff);
                int32_t e2 = (int32_t)(keys[i + 1] & 0x7fffffff);
                if (c->successor != NULL) {  /* topology._rotation's two writes per pair */
                    c->successor[e1] = next_corner(e2);
                    c->successor[e2] = next_corner(e1);
                } else {
                    c->first[out + pairs] = e1 < e2 ? e1 : e2;
                    c->second[out + pairs] = e1 < e2 ? e2 : e1;
                }
                pairs++;
            } else {
                if (j - i != 2) twice = 0;
                if (c->successor != NULL)  /* an edge in no pair: its corner joins nothing */
                    for (int64_t k = i; k < j; k++) {
                        int32_t e = (int32_t)(keys[k] & 0x7fffffff);
                        c->successor[e] = e;
                    }
            }
            i = j;
        }
        start = end[v];
    }
    c->pairs[t] = pairs;
    c->twice[t] = twice;
}

/* Edge pairing without a global sort: the directed edges (edge e runs from corner e's vertex
   to the next corner's) bucketed by their smaller vertex (a counting sort), each bucket
   sorted by (larger vertex, direction, id), a run of one larger vertex being one undirected
   edge. Writes each undirected edge shared by exactly two directed edges that run in
   opposite directions as (first, second), first < second, in order of the smaller vertex;
   returns their count, and through watertight whether every undirected edge has exactly two
   directed edges. Scratch: counts (threads * (vertex count + 1)), bucket (3 face_count);
   first and second hold 3 face_count / 2. Where first and second are NULL, the pairs are
   written as the rotation about each vertex instead (successor, 3 face_count: for a pair,
   each edge's corner continues as the corner after the other's; every other corner is its
   own successor): the same rotation sl_fans builds from pairs, with no pair arrays. */
int64_t sl_edge_pairs(const int32_t *faces, int64_t face_count, int64_t vertex_count,
                      int32_t *counts, int64_t *bucket, int32_t *first, int32_t *second,
                      int32_t *successor, int32_t *watertight, int threads) {
    threads = thread_count(threads);
    pairs_t c = {faces, face_count, vertex_count, counts, bucket, first, second, successor,
                 {0}, {0}, {0}};
    in_parallel(threads, count_part, &c);
    /* thread t's offset into bucket v: all of v - 1's edges, then the threads before t's */
    int64_t running = 0;
    for (int64_t v = 0; v < vertex_count; v++) {
        for (int t = 0; t < threads; t++) {
            int32_t *count = counts + (int64_t)t * (vertex_count + 1) + v;
            int32_t here = *count;
            *count = (int32_t)running;
            running += here;
        }
    }
    in_parallel(threads, fill_part, &c);  /* thread t's offsets end where t + 1's begin */
    in_parallel(threads, match_part, &c);
    int64_t pairs = 0;
    int32_t twice = 1;
    for (int t = 0; t < threads; t++) {  /* the threads' runs of pairs, moved together */
        if (successor == NULL && c.out[t] != pairs) {
            memmove(first + pairs, first + c.out[t], sizeof(int32_t) * (size_t)c.pairs[t]);
            memmove(second + pairs, second + c.out[t], sizeof(int32_t) * (size_t)c.pairs[t]);
        }
        pairs += c.pairs[t];
        twice &= c.twice[t];
    }
    *watertight = twice;
    return pairs;
}

/* ---- crease fans ------------------------------------------------------------------------- */

typedef struct {
    const double *pos;
    const int32_t *faces;
    int64_t face_count, vertex_count;
    const int32_t *first, *second;
    int64_t pair_count;
    const float *normals;
    double limit_squared;
    int64_t walk_limit;
    int32_t *successor;
    int32_t *valence;  /* corners per vertex (3 face_count < 2^31) */
    uint8_t *several;
    int32_t *start;
    int64_t split[MAX_THREADS];  /* each thread's count of one-fan vertices */
} fans_t;

/* How far the crease test's chord from float32 normals can lie from the chord of the float64
   normals they were rounded from: each unit normal moves by at most 2^-24 (half an ulp per
   component, relative), the difference of two by 2^-23, and |n_a - n_b|^2 (at most 4) by
   2^-23 (2 |n_a - n_b| + 2^-23) <= 4.8e-7; the sums' own rounding adds ~1e-15. Twice that. */
#define CHORD_SLACK 1e-6

/* |n_a - n_b|^2 summed x, y, then z (as topology._within_chord sums it). */
static inline double chord_of(double ax, double ay, double az, double bx, double by,
                              double bz) {
    double dx = ax - bx, dy = ay - by, dz = az - bz;
    double chord = dx * dx;
    chord = chord + dy * dy;
    return chord + dz * dz;
}

/* Face f's unit normal in float64, as the normals' face pass computes it. */
static inline void face_unit(const double *pos, const int32_t *faces, int64_t f, double *n) {
    EDGES(pos, faces, f);
    double divisor = length > 0 ? length : 1.0;
    n[0] = cx / divisor;
    n[1] = cy / divisor;
    n[2] = cz / divisor;
}

/* Whether corners a's and b's faces join: the chord of their float64 unit normals within the
   limit (topology._within_chord's test). Decided from the float32 normals where their chord
   lies more than CHORD_SLACK from the limit, else from the float64 normals made again from
   the positions: the same answer as the float64 test always. */
static inline int joins(const fans_t *c, int32_t a, int32_t b) {
    const float *na = c->normals + 3 * (int64_t)(a / 3);
    const float *nb = c->normals + 3 * (int64_t)(b / 3);
    double chord = chord_of(na[0], na[1], na[2], nb[0], nb[1], nb[2]);
    if (chord <= c->limit_squared - CHORD_SLACK) return 1;
    if (chord > c->limit_squared + CHORD_SLACK) return 0;
    double ua[3], ub[3];
    face_unit(c->pos, c->faces, a / 3, ua);
    face_unit(c->pos, c->faces, b / 3, ub);
    return chord_of(ua[0], ua[1], ua[2], ub[0], ub[1], ub[2]) <= c->limit_squared;
}

static void rotation_part(void *context, int t, int n) {
    fans_t *c = context;
    int64_t corners = 3 * c->face_count;
    for (int64_t k = part(corners, t, n); k < part(corners, t + 1, n); k++)
        c->successor[k] = (int32_t)k;
}

/* After the identity where some corners are in no pair (a call of its own: threads split
   corners and pairs differently); pairs share no corner, so each thread writes only its
   pairs' corners, joined or (a crease) each its own successor. */
static void joined_part(void *context, int t, int n) {
    fans_t *c = context;
    int64_t hi = part(c->pair_count, t + 1, n);
    for (int64_t p = part(c->pair_count, t, n); p < hi; p++) {
        if (p + AHEAD < hi) {
            __builtin_prefetch(c->normals + 3 * (int64_t)(c->first[p + AHEAD] / 3));
            __builtin_prefetch(c->normals + 3 * (int64_t)(c->second[p + AHEAD] / 3));
            __builtin_prefetch(c->successor + c->first[p + AHEAD], 1);
            __builtin_prefetch(c->successor + c->second[p + AHEAD], 1);
        }
        int32_t a = c->first[p], b = c->second[p];
        if (c->limit_squared >= 0) {  /* the chord test of topology._within_chord */
            if (!joins(c, a, b)) {  /* a crease */
                c->successor[a] = a;
                c->successor[b] = b;
                continue;
            }
        }
        c->successor[a] = next_corner(b);
        c->successor[b] = next_corner(a);
    }
}

/* The chord test where the pairing wrote the rotation (sl_edge_pairs with a successor): a
   joined corner's partner across its edge is the corner before its successor. Each pair is
   tested by its smaller corner, as joined_part tests it (the same difference of the normals),
   and a crease makes both corners their own successors. A thread may thus write a corner in
   another thread's range, but only a corner whose pair that thread leaves alone: it reads
   the corner (relaxed atomics: either value tells it so) and skips it. */
static void chord_part(void *context, int t, int n) {
    fans_t *c = context;
    int64_t corners = 3 * c->face_count;
    int64_t hi = part(corners, t + 1, n);
    for (int64_t k = part(corners, t, n); k < hi; k++) {
        if (k + AHEAD < hi) {
            int32_t ahead = __atomic_load_n(c->successor + k + AHEAD, __ATOMIC_RELAXED);
            __builtin_prefetch(c->normals + 3 * (int64_t)(ahead / 3));
        }
        int32_t s = __atomic_load_n(c->successor + k, __ATOMIC_RELAXED);
        int32_t partner = s % 3 == 0 ? s + 2 : s - 1;
        if (s == k || partner < k) continue;  /* alone, or the partner's test */
        if (!joins(c, (int32_t)k, partner)) {
            __atomic_store_n(c->successor + k, (int32_t)k, __ATOMIC_RELAXED);
            __atomic_store_n(c->successor + partner, partner, __ATOMIC_RELAXED);
        }
    }
}

/* Each thread its vertices' corner counts and last corners (scanning every corner). */
static void count_corners_part(void *context, int t, int n) {
    fans_t *c = context;
    int64_t low = part(c->vertex_count, t, n), high = part(c->vertex_count, t + 1, n);
    for (int64_t v = low; v < high; v++) {
        c->valence[v] = 0;
        c->several[v] = 1;  /* until its walk says otherwise (a vertex of no corner stays) */
    }
    for (int64_t k = 0; k < 3 * c->face_count; k++) {  /* each thread: its vertices' corners */
        int64_t v = c->faces[k];
        if (v < low || v >= high) continue;
        c->valence[v]++;
        c->start[v] = (int32_t)k;  /* the last corner of each vertex */
    }
}

/* The walks in corner order (each vertex at its last corner), not vertex order: a fan's
   corners lie near the corners of the faces around it, which the faces' order keeps together
   better than a file's vertex numbering does (measured at 5.2M faces: this pass 249 ->
   176-192 ms on one thread, 150 -> 143 ms on two, interleaved). Each thread takes the
   vertices whose last corner lies in its share of the corners (each vertex has one: every
   vertex is walked once, and what a walk writes is its vertex's own). Whether the corners
   make one fan does not depend on where the walk starts: a corner's successor is a corner of
   the same vertex, so the walk returns after exactly its corner count only when they are one
   cycle. */
static void walk_part(void *context, int t, int n) {
    fans_t *c = context;
    int64_t corners = 3 * c->face_count, one_fans = 0;
    for (int64_t k = part(corners, t, n); k < part(corners, t + 1, n); k++) {
        int64_t v = c->faces[k];
        if (c->start[v] != k) continue;
        int64_t corner_count = c->valence[v];
        int one_fan = 0;
        if (corner_count <= c->walk_limit) {
            int32_t current = (int32_t)k;
            for (int64_t step = 1; step <= corner_count; step++) {
                current = c->successor[current];
                if (current == k) {
                    one_fan = step == corner_count;
                    break;
                }
            }
        }
        c->several[v] = (uint8_t)!one_fan;
        one_fans += one_fan;
    }
    c->split[t] = one_fans;
}

/* Crease fans, up to the general search: the rotation about each vertex across the pairs
   whose faces' unit normals are within the chord limit (all pairs when limit_squared < 0;
   normals: sl_vertex_sums' float32 rows, pos: the positions they were made from, for the
   pairs near the limit), each vertex's corner count, and which vertices are not one closed
   fan (several[v] = 1: more corners than walk_limit, or the walk from its last corner does
   not return after exactly its corner count). successor: identity where nothing joins.
   Where first is NULL, successor holds sl_edge_pairs' rotation already and the chord test is
   made on it in place. Returns the count of such vertices. Scratch: start (vertex count). */
int64_t sl_fans(const double *pos, const int32_t *faces, int64_t face_count,
                int64_t vertex_count, const int32_t *first, const int32_t *second,
                int64_t pair_count, const float *normals, double limit_squared,
                int64_t walk_limit, int32_t *successor, int32_t *valence, uint8_t *several,
                int32_t *start, int threads) {
    fans_t c = {pos, faces, face_count, vertex_count, first, second, pair_count, normals,
                limit_squared, walk_limit, successor, valence, several, start, {0}};
    if (first == NULL) {  /* the pairing's rotation: only the chord test is left */
        if (limit_squared >= 0) in_parallel(threads, chord_part, &c);
    } else {
        if (2 * pair_count != 3 * face_count)  /* corners in no pair: identity first */
            in_parallel(threads, rotation_part, &c);
        in_parallel(threads, joined_part, &c);  /* where every corner is paired, all of them */
    }
    in_parallel(threads, count_corners_part, &c);
    in_parallel(threads, walk_part, &c);
    return vertex_count - summed(c.split);  /* the split: every vertex not one closed fan */
}

/* ---- the shared layout's vanish check ------------------------------------------------------ */

typedef struct {
    const float *normal;
    int64_t stride;
    const uint32_t *indices;
    int64_t face_count;
    float margin;
    int32_t safe;  /* cleared by any thread that finds a triangle failing */
} vanish_t;

/* Whether every triangle of a strip passes, from its corners' normals (component-wise
   arrays, corner k's x in n[3 k]): no branch, so in vector registers (see strip_units). */
CLONED static int strip_never_vanish(int64_t count, float margin, float n[9][STRIP]) {
    int failed = 0;
    for (int64_t i = 0; i < count; i++) {
        float s0 = n[0][i] + n[3][i] + n[6][i], s1 = n[1][i] + n[4][i] + n[7][i],
              s2 = n[2][i] + n[5][i] + n[8][i];
        float length = sqrtf(s0 * s0 + s1 * s1 + s2 * s2);
        int pass = 1;
        for (int k = 0; k < 3; k++) {
            float dot = n[3 * k][i] * s0 + n[3 * k + 1][i] * s1 + n[3 * k + 2][i] * s2;
            pass &= dot > margin * length;
        }
        failed |= !pass;
    }
    return !failed;
}

static void vanish_part(void *context, int t, int n) {
    vanish_t *c = context;
    float normals[9][STRIP];
    int64_t high = part(c->face_count, t + 1, n);
    for (int64_t strip = part(c->face_count, t, n); strip < high; strip += STRIP) {
        if (!__atomic_load_n(&c->safe, __ATOMIC_RELAXED)) return;  /* another thread failed */
        int64_t count = high - strip < STRIP ? high - strip : STRIP;
        for (int64_t i = 0; i < count; i++)
            for (int k = 0; k < 3; k++) {
                int64_t vertex = c->indices[3 * (strip + i) + k];
                const float *corner = c->normal + c->stride * vertex;
                normals[3 * k][i] = corner[0];
                normals[3 * k + 1][i] = corner[1];
                normals[3 * k + 2][i] = corner[2];
            }
        if (!strip_never_vanish(count, c->margin, normals)) {
            __atomic_store_n(&c->safe, 0, __ATOMIC_RELAXED);
            return;
        }
    }
}

/* The shared layout's check that no interpolated normal can vanish, on float32 normals
   (rows `stride` floats apart, as in the interleaved vertex buffer) and uint32 triangles:
   for each triangle, s = n0 + n1 + n2 and n_k . s > margin |s| for each corner. Returns 1
   when every triangle passes. */
int32_t sl_normals_never_vanish(const float *normal, int64_t stride,
                                const uint32_t *indices, int64_t face_count, float margin,
                                int threads) {
    vanish_t c = {normal, stride, indices, face_count, margin, 1};
    in_parallel(threads, vanish_part, &c);
    return c.safe;
}

/* ---- unit vertex normals from the sums ----------------------------------------------------- */

typedef struct {
    const double *sums, *total;
    int64_t row_stride, total_stride, count;
    double cancel;
    double *unit;
    uint8_t *cancelled;
    int64_t found[MAX_THREADS];
} unit_t;

static void unit_part(void *context, int t, int n) {
    unit_t *c = context;
    int64_t found = 0;
    for (int64_t g = part(c->count, t, n); g < part(c->count, t + 1, n); g++) {
        const double *s = c->sums + c->row_stride * g;
        double x = s[0], y = s[1], z = s[2];
        double length = sqrt((x * x + z * z) + y * y);  /* einsum's order, as above */
        int gone = !(length > c->cancel * c->total[c->total_stride * g]);
        double divisor = gone ? 1.0 : length;
        c->unit[3 * g] = x / divisor;
        c->unit[3 * g + 1] = y / divisor;
        c->unit[3 * g + 2] = z / divisor;
        c->cancelled[g] = (uint8_t)gone;
        found += gone;
    }
    c->found[t] = found;
}

/* normals._unit_sums up to the fallback: each sum (rows `row_stride` doubles apart) divided
   by its length unless the length is at most cancel * total (cancelled: divided by 1 and
   marked). Writes (count, 3) rows; returns how many were cancelled. */
int64_t sl_unit_sums(const double *sums, int64_t row_stride, const double *total,
                     int64_t total_stride, int64_t count, double cancel, double *unit,
                     uint8_t *cancelled, int threads) {
    unit_t c = {sums, total, row_stride, total_stride, count, cancel, unit, cancelled, {0}};
    in_parallel(threads, unit_part, &c);
    return summed(c.found);
}

/* ---- vertices numbered in the order the faces first use them ------------------------------ */

/* vertex_order.first_use_order: new_index[v] is the rank of vertex v's first corner among the
   used vertices' first corners (corners in order); vertices no corner uses follow, in their
   own order. order[r] is the vertex numbered r. renumbered (corners; it may be faces itself)
   gets the faces in the new numbers, written only where *identity comes back 0 (the numbering
   is not the given one). Returns the count of used vertices, or -1 at the first index outside
   0..vertex_count - 1 (validation reports those), with faces as they were given. One pass
   on one thread: each number depends on the corners before it. */
int64_t sl_first_use(const int32_t *faces, int64_t corners, int64_t vertex_count,
                     int32_t *new_index, int32_t *order, int32_t *renumbered,
                     int32_t *identity) {
    memset(new_index, 0xff, sizeof(int32_t) * (size_t)vertex_count);  /* -1: not used yet */
    int32_t next = 0;
    int64_t c = 0;
    for (; c < corners; c++) {  /* while each new vertex is the next number, nothing to write */
        uint32_t v = (uint32_t)faces[c];
        if (v >= (uint64_t)vertex_count) return -1;
        if (new_index[v] < 0) {
            if ((int32_t)v != next) break;
            new_index[v] = next;
            order[next++] = (int32_t)v;
        }
    }
    int same = c == corners;
    if (!same) {
        int64_t written_from = c;
        if (renumbered != faces) memcpy(renumbered, faces, sizeof(int32_t) * (size_t)c);
        for (; c < corners; c++) {
            uint32_t v = (uint32_t)faces[c];
            if (v >= (uint64_t)vertex_count) {
                if (renumbered == faces)  /* in place: each corner written is put back */
                    for (int64_t k = written_from; k < c; k++)
                        renumbered[k] = order[renumbered[k]];
                return -1;
            }
            int32_t r = new_index[v];
            if (r < 0) {
                r = next++;
                new_index[v] = r;
                order[r] = (int32_t)v;
            }
            renumbered[c] = r;
        }
    }
    int64_t used = next;
    for (int64_t v = 0; v < vertex_count; v++) {
        if (new_index[v] >= 0) continue;
        same &= v == next;
        new_index[v] = next;
        order[next++] = (int32_t)v;
    }
    *identity = same;
    return used;
}

typedef struct {
    const double *rows;
    const int32_t *order;
    int64_t count;
    double *out;
    int64_t unfinished[MAX_THREADS];
} gather_t;

static void gather_part(void *context, int t, int n) {
    gather_t *c = context;
    int64_t unfinished = 0;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++) {
        const double *in = c->rows + 3 * (int64_t)c->order[r];
        c->out[3 * r] = in[0];
        c->out[3 * r + 1] = in[1];
        c->out[3 * r + 2] = in[2];
        unfinished += !(isfinite(in[0]) && isfinite(in[1]) && isfinite(in[2]));
    }
    c->unfinished[t] = unfinished;
}

/* out[r] = rows[order[r]] for (count, 3) double rows: np.take(rows, order, axis=0). Returns
   how many rows have a coordinate that is not finite (NaN or infinite). */
int64_t sl_gather_rows(const double *rows, const int32_t *order, int64_t count, double *out,
                       int threads) {
    gather_t c = {rows, order, count, out, {0}};
    in_parallel(threads, gather_part, &c);
    return summed(c.unfinished);
}

/* ---- welding: a hash of each row --------------------------------------------------------- */

typedef struct {
    const double *rows;
    int64_t count, columns;
    uint64_t *hashed;
} hash_t;

static void hash_part(void *context, int t, int n) {
    hash_t *c = context;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++) {
        uint64_t h = 0;
        for (int64_t k = 0; k < c->columns; k++) {
            double value = c->rows[c->columns * r + k] + 0.0;  /* -0.0 + 0.0 is +0.0 */
            uint64_t bits;
            memcpy(&bits, &value, sizeof bits);
            h = (h ^ bits) * 0x100000001B3ull;  /* wraps, as a hash should */
            h ^= h >> 29;
        }
        c->hashed[r] = h;
    }
}

/* topology._may_repeat's hash of each (count, columns) row of doubles, -0.0 taken as +0.0:
   equal rows have equal hashes, so distinct hashes prove the rows distinct. */
void sl_row_hashes(const double *rows, int64_t count, int64_t columns, uint64_t *hashed,
                   int threads) {
    hash_t c = {rows, count, columns, hashed};
    in_parallel(threads, hash_part, &c);
}

/* ---- bounding box ------------------------------------------------------------------------ */

typedef struct {
    const double *rows;
    int64_t count;
    double low[MAX_THREADS][3], high[MAX_THREADS][3];
} bounds_t;

static void bounds_part(void *context, int t, int n) {
    bounds_t *c = context;
    double low[3] = {INFINITY, INFINITY, INFINITY}, high[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++) {
        for (int k = 0; k < 3; k++) {
            double value = c->rows[3 * r + k];
            if (value < low[k]) low[k] = value;
            if (value > high[k]) high[k] = value;
        }
    }
    memcpy(c->low[t], low, sizeof low);
    memcpy(c->high[t], high, sizeof high);
}

/* The per-axis minimum and maximum of (count, 3) finite rows (count >= 1) into low, high;
   min and max are exact, so these are NumPy's. (-0.0 and +0.0 compare equal: either may be
   reported, and either gives the same centre.) */
void sl_bounds(const double *rows, int64_t count, double *low, double *high, int threads) {
    if (threads > count) threads = (int)count;
    bounds_t c = {rows, count, {{0}}, {{0}}};
    in_parallel(threads, bounds_part, &c);
    for (int k = 0; k < 3; k++) {
        low[k] = INFINITY;
        high[k] = -INFINITY;
    }
    for (int t = 0; t < (threads < 1 ? 1 : threads); t++) {
        for (int k = 0; k < 3; k++) {
            if (c.low[t][k] < low[k]) low[k] = c.low[t][k];
            if (c.high[t][k] > high[k]) high[k] = c.high[t][k];
        }
    }
}

typedef struct {
    const double *rows;
    int64_t count;
    double largest[MAX_THREADS];
} norm_t;

static void norm_part(void *context, int t, int n) {
    norm_t *c = context;
    double largest = 0.0;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++) {
        const double *p = c->rows + 3 * r;
        double squared = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];  /* (x^2 + y^2) + z^2 */
        if (squared > largest) largest = squared;
    }
    c->largest[t] = largest;
}

/* The largest x^2 + y^2 + z^2 of (count, 3) finite rows (0 for none), summed as
   prepared._largest_norm sums it; the maximum is exact, so it is NumPy's. */
double sl_largest_norm_squared(const double *rows, int64_t count, int threads) {
    norm_t c = {rows, count, {0}};
    in_parallel(threads, norm_part, &c);
    double largest = 0.0;
    for (int t = 0; t < MAX_THREADS; t++)  /* unused threads' entries are 0 */
        if (c.largest[t] > largest) largest = c.largest[t];
    return largest;
}

/* ---- the layout's interleaved float32 vertex buffer ----------------------------------------- */

typedef struct {
    const double *rows;
    int64_t count, stride, column;
    float *buffer;
} interleave_t;

static void interleave_part(void *context, int t, int n) {
    interleave_t *c = context;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++) {
        float *out = c->buffer + c->stride * r + c->column;
        const double *in = c->rows + 3 * r;
        out[0] = (float)in[0];  /* round to nearest, as NumPy's float64 -> float32 */
        out[1] = (float)in[1];
        out[2] = (float)in[2];
    }
}

/* (count, 3) double rows written as float32 into columns column..column + 2 of a buffer of
   rows `stride` floats long. */
void sl_interleave(const double *rows, int64_t count, float *buffer, int64_t stride,
                   int64_t column, int threads) {
    interleave_t c = {rows, count, stride, column, buffer};
    in_parallel(threads, interleave_part, &c);
}

/* ---- recentring ------------------------------------------------------------------------- */

typedef struct {
    const double *rows, *center;
    int64_t count;
    double *out;
} recentre_t;

static void recentre_part(void *context, int t, int n) {
    recentre_t *c = context;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++)
        for (int k = 0; k < 3; k++) c->out[3 * r + k] = c->rows[3 * r + k] - c->center[k];
}

/* out = rows - center for (count, 3) rows: NumPy's broadcast subtraction, on the cores. */
void sl_recentre(const double *rows, int64_t count, const double *center, double *out,
                 int threads) {
    recentre_t c = {rows, center, count, out};
    in_parallel(threads, recentre_part, &c);
}

/* ---- rows of a strided view copied together ----------------------------------------------- */

typedef struct {
    const unsigned char *source;
    int64_t stride, row_bytes, count;
    unsigned char *out;
} rows_t;

static void rows_part(void *context, int t, int n) {
    rows_t *c = context;
    for (int64_t r = part(c->count, t, n); r < part(c->count, t + 1, n); r++)
        memcpy(c->out + c->row_bytes * r, c->source + c->stride * r, (size_t)c->row_bytes);
}

/* count rows of row_bytes each, `stride` bytes apart from `source` (a file's records: a
   PLY face's list of indices), copied one after another into out, byte for byte. */
void sl_copy_rows(const unsigned char *source, int64_t stride, int64_t row_bytes,
                  int64_t count, unsigned char *out, int threads) {
    rows_t c = {source, stride, row_bytes, count, out};
    in_parallel(threads, rows_part, &c);
}
