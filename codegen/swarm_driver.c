/* ---- the generic driver (hand-written; codegen/swarm_driver.c) --------------------
 * Orders the generated per-vehicle loops into the swarm's RK4 step and the log: no
 * equation is written here. Per RK4 stage j: the stage state's rows the edge term reads
 * (proj_j, into Z), the neighbour sums (the edge term summed over A in CSR), the
 * per-vehicle rate at the stage state (rate_j: the stage combination and the rate in one
 * loop, g_i in the eta rows, so no stage state is stored), then the coupling
 * H dEta/dt = g solved row by row with the sparse LU factors of H. The last stage's
 * loop also writes rk4's rows that need no solved rate into the other state buffer and
 * k_rk4_eta the eta rows after the solve, over the state itself (a vehicle with sensors:
 * into the other buffer, and the two swap).
 * Inside, every per-vehicle array is blocked (structure of arrays per block of
 * AUVSWARM_LANES followers, a block's rows one after the other: element r of follower v
 * at AUVSWARM_AT(rows, r, v)), so a loop reads each array in order whatever N and its
 * rows; the loops run over tiles of AUVSWARM_TILE followers (a call each, the unit the
 * threads share). The macros come from codegen/swarm_kernel.py, before the loops that
 * use them; the caller's arrays are plain structure of arrays, element r of follower v
 * at [r * n + v].
 */

#include <time.h>
#if defined(__x86_64__) && defined(__SSE2__)
#include <immintrin.h>
#endif

typedef struct {
  casadi_int n;                                    /* followers */
  const double *lp, *D_off, *prm, *b;              /* leader, offsets (3 x n SoA), b (n) */
  const casadi_int *a_ptr, *a_col; const double *a_val;   /* A, CSR */
  /* P_r H P_c = L U: L unit lower (strict part, CSR), U upper (strict part, CSR) */
  const casadi_int *l_ptr, *l_col; const double *l_val;
  const casadi_int *u_ptr, *u_col; const double *u_val, *u_diag;
  const casadi_int *perm_r, *perm_c;
  double *work;                                    /* auvswarm_work(n) doubles */
  casadi_int threads;          /* > 1: the loops over tiles shared with the pool's threads */
  double *tune;   /* NULL: always `threads`; else AUVSWARM_NTUNE doubles (zeros at first)
                     in which the driver chooses, step by step, serial or `threads` */
  void *pool;                  /* auvswarm_pool_new(threads - 1) (codegen/swarm_pool.c) */
} auvswarm_swarm;

typedef void (*auvswarm_loop)(casadi_int, const double* const*, const casadi_int*, double* const*,
                              const casadi_int*, casadi_int);

/* the work buffer, in rows of padded(n) doubles */
enum { W_K = 0, W_XS = AUVSWARM_NSTAGE * AUVSWARM_NX, W_XT = W_XS + AUVSWARM_NX,
       W_Z = W_XT + AUVSWARM_NX, W_Y = W_Z + AUVSWARM_NX, W_OUT = W_Y + AUVSWARM_NSUM, W_DIST = W_OUT + AUVSWARM_NOUT,
       W_DOFF = W_DIST + AUVSWARM_NDIST, W_B = W_DOFF + 3, W_SCRATCH = W_B + 1,
       W_ROWS = W_SCRATCH + AUVSWARM_ETA1 - AUVSWARM_ETA0 };

static casadi_int auvswarm_padded(casadi_int n) {
  return (n + AUVSWARM_TILE - 1) / AUVSWARM_TILE * AUVSWARM_TILE;
}

casadi_int auvswarm_work(casadi_int n) { return W_ROWS * auvswarm_padded(n); }

const char* auvswarm_meta(void) { return AUVSWARM_META; }

static double* auvswarm_w(const auvswarm_swarm* s, casadi_int row) {
  return s->work + row * auvswarm_padded(s->n);
}

/* the followers a loop runs from t0 on: the rest of its tile, up to a whole number of
 * vectors (the lanes past n repeat follower n - 1 and are never read back), so that
 * every follower takes the same vector path whatever N */
static casadi_int auvswarm_count(casadi_int n, casadi_int t0) {
  casadi_int rest = (n - t0 + AUVSWARM_LANES - 1) / AUVSWARM_LANES * AUVSWARM_LANES;
  return rest < AUVSWARM_TILE ? rest : AUVSWARM_TILE;
}

/* a block's row: w contiguous doubles (an inline vector copy: at N = 6 a library memcpy
 * a row, 66 rows a log, cost more than the copies) */
static inline void auvswarm_row_copy(double* restrict dst, const double* restrict src,
                                     casadi_int w) {
  casadi_int v;
  #pragma omp simd
  for (v = 0; v < w; ++v) dst[v] = src[v];
}

/* plain (rows x n) -> tiled, the lanes past n as follower n - 1, a block's row at a time
 * (AUVSWARM_AT element by element cost more than the copy) */
static void auvswarm_pack(const double* src, casadi_int rows, casadi_int n, double* dst) {
  casadi_int b0, r, v, w;
  for (b0 = 0; b0 < n; b0 += AUVSWARM_LANES) {
    w = n - b0 < AUVSWARM_LANES ? n - b0 : AUVSWARM_LANES;
    for (r = 0; r < rows; ++r) {
      double* d = dst + b0 * rows + r * AUVSWARM_LANES;
      auvswarm_row_copy(d, src + r * n + b0, w);
      for (v = w; v < AUVSWARM_LANES; ++v) d[v] = d[w - 1];
    }
  }
}

static void auvswarm_unpack(const double* src, casadi_int rows, casadi_int n, double* dst) {
  casadi_int b0, r, w;
  for (b0 = 0; b0 < n; b0 += AUVSWARM_LANES) {
    w = n - b0 < AUVSWARM_LANES ? n - b0 : AUVSWARM_LANES;
    for (r = 0; r < rows; ++r)
      auvswarm_row_copy(dst + r * n + b0, src + b0 * rows + r * AUVSWARM_LANES, w);
  }
}

/* auvswarm_unpack into a log buffer, which the kernel never reads again: row by row with
 * non-temporal stores on x86-64 (the log, (NX + NOUT) x n a logged step, neither fetched
 * into the caches before it is written nor evicting the work buffer from them) */
static void auvswarm_unpack_log(const double* src, casadi_int rows, casadi_int n,
                                double* dst) {
#if defined(__x86_64__) && defined(__SSE2__)
  casadi_int b0, r, v, w;
  long long bits;   /* a double's bits (memcpy: no aliasing of the double as an integer) */
  for (r = 0; r < rows; ++r) {
    double* d = dst + r * n;
    for (b0 = 0; b0 < n; b0 += AUVSWARM_LANES) {
      const double* q = src + b0 * rows + r * AUVSWARM_LANES;
      w = n - b0 < AUVSWARM_LANES ? n - b0 : AUVSWARM_LANES;
      for (v = 0; v < w; ++v) {
        memcpy(&bits, q + v, sizeof bits);
        _mm_stream_si64((long long*)(d + b0 + v), bits);
      }
    }
  }
  _mm_sfence();
#else
  auvswarm_unpack(src, rows, n, dst);
#endif
}

static casadi_int auvswarm_ntiles(const auvswarm_swarm* s) {
  return (s->n + AUVSWARM_TILE - 1) / AUVSWARM_TILE;
}

/* the pool of a step's loops: none when the step runs serial */
static void* auvswarm_pool_of(const auvswarm_swarm* s) {
  return s->threads > 1 ? s->pool : NULL;
}

typedef struct {
  const auvswarm_swarm* s; auvswarm_loop f; int nin, nout;
  const double* const* arg; const casadi_int* in_rows;
  double* const* res; const casadi_int* out_rows;
} auvswarm_tiles_job;

/* From this many tiles on (the work buffer a few times the L2 cache) a loop prefetches
 * the next tile's state and rate rows while it runs one, and each block's loop the rows
 * of the block after it (the loop's `ahead`); the solve a few blocks ahead of its
 * gather and scatter. Measured side by side: the tile's prefetch ahead at N = 6,000 in
 * every pair, at 10,000 in most, behind at 600 (the tiles stay in the L2 cache there);
 * the blocks' and the solve's a few per cent at N >= 6,000 (docs/generated-c.md). */
enum { AUVSWARM_PREFETCH_TILES = 32, AUVSWARM_SOLVE_AHEAD = 4 * AUVSWARM_LANES };

/* the tile after (a, r)'s into the L2 cache: the inputs of NX rows (the state, the
 * rates), the bulk of what a loop reads, and the outputs */
static void auvswarm_prefetch(const auvswarm_tiles_job* j, const double* const* a,
                              double* const* r) {
  casadi_int k, o;
  for (k = 0; k < j->nin; ++k)
    if (j->in_rows[k] == AUVSWARM_NX)
      for (o = 0; o < AUVSWARM_NX * AUVSWARM_TILE; o += 8)
        __builtin_prefetch(a[k] + AUVSWARM_NX * AUVSWARM_TILE + o, 0, 2);
  for (k = 0; k < j->nout; ++k)
    for (o = 0; o < j->out_rows[k] * AUVSWARM_TILE; o += 8)
      __builtin_prefetch(r[k] + j->out_rows[k] * AUVSWARM_TILE + o, 1, 2);
}

static void auvswarm_tile(const void* ctx, casadi_int tile) {
  const auvswarm_tiles_job* j = (const auvswarm_tiles_job*)ctx;
  const double* a[AUVSWARM_MAXIN];
  double* r[AUVSWARM_MAXOUT];
  casadi_int k, t0 = tile * AUVSWARM_TILE;
  for (k = 0; k < j->nin; ++k) a[k] = j->in_rows[k] ? j->arg[k] + t0 * j->in_rows[k] : j->arg[k];
  for (k = 0; k < j->nout; ++k) r[k] = j->res[k] + t0 * j->out_rows[k];
  int ahead = auvswarm_ntiles(j->s) >= AUVSWARM_PREFETCH_TILES;
  if (ahead && tile + 1 < auvswarm_ntiles(j->s)) auvswarm_prefetch(j, a, r);
  j->f(auvswarm_count(j->s->n, t0), a, j->in_rows, r, j->out_rows, ahead ? AUVSWARM_LANES : 0);
}

/* f over every tile: arg[k] / res[k] point into tiled arrays of rows[k] rows (0: shared) */
static void auvswarm_tiles(const auvswarm_swarm* s, auvswarm_loop f, int nin,
                           const double* const* arg, const casadi_int* in_rows, int nout,
                           double* const* res, const casadi_int* out_rows) {
  auvswarm_tiles_job j = {s, f, nin, nout, arg, in_rows, res, out_rows};
  auvswarm_parallel(auvswarm_pool_of(s), auvswarm_ntiles(s), auvswarm_tile, &j);
}

typedef struct { const auvswarm_swarm* s; const double* x; double* Y; } auvswarm_sums_job;

static void auvswarm_sum_tile(const void* ctx, casadi_int tile) {
  const auvswarm_sums_job* j = (const auvswarm_sums_job*)ctx;
  const auvswarm_swarm* s = j->s;
  casadi_int i, e, r, end = (tile + 1) * AUVSWARM_TILE < s->n ? (tile + 1) * AUVSWARM_TILE : s->n;
  for (i = tile * AUVSWARM_TILE; i < end; ++i) {
    double acc[AUVSWARM_NSUM] = {0};
    for (e = s->a_ptr[i]; e < s->a_ptr[i + 1]; ++e) k_edge(i, s->a_col[e], j->x, s->a_val[e], acc);
    for (r = 0; r < AUVSWARM_NSUM; ++r) j->Y[AUVSWARM_AT(AUVSWARM_NSUM, r, i)] = acc[r];
  }
}

/* the neighbour sums of every follower into the tiled Y (NSUM rows), from the tiled x
 * (NX rows, of which the edge term reads a few) */
static void auvswarm_sums(const auvswarm_swarm* s, const double* x, double* Y) {
  auvswarm_sums_job j = {s, x, Y};
  auvswarm_parallel(auvswarm_pool_of(s), auvswarm_ntiles(s), auvswarm_sum_tile, &j);
}

/* at a block's first follower i: the eta rows c0.. of the block AUVSWARM_SOLVE_AHEAD
 * followers on into the cache (write: for the scatter) */
static inline void auvswarm_solve_prefetch(const double* k, casadi_int c0, casadi_int nc,
                                           casadi_int i, int write) {
  casadi_int c;
  if (i % AUVSWARM_LANES != 0) return;
  for (c = 0; c < nc; ++c) {
    const double* p = k + AUVSWARM_AT(AUVSWARM_NX, AUVSWARM_ETA0 + c0 + c, i + AUVSWARM_SOLVE_AHEAD);
    if (write) __builtin_prefetch(p, 1, 3);
    else __builtin_prefetch(p, 0, 3);
  }
}

/* columns c0..c0 + nc - 1 of the eta rows of the tiled k (NX rows) <- H^-1 (those
 * columns): the right-hand sides solved together, interleaved, so that the triangular
 * solves' chains of dependent operations overlap, in scratch rows c0.. of their own (no
 * cache line shared with another group's) */
static inline void auvswarm_solve_cols(const auvswarm_swarm* s, double* k, casadi_int c0,
                                       casadi_int nc) {
  casadi_int n = s->n, i, e, c;
  double* y = auvswarm_w(s, W_SCRATCH + c0);
  int ahead = auvswarm_ntiles(s) >= AUVSWARM_PREFETCH_TILES;
  for (i = 0; i < n; ++i) {
    if (ahead) auvswarm_solve_prefetch(k, c0, nc, i, 0);
    for (c = 0; c < nc; ++c)
      y[s->perm_r[i] * nc + c] = k[AUVSWARM_AT(AUVSWARM_NX, AUVSWARM_ETA0 + c0 + c, i)];
  }
  for (i = 0; i < n; ++i) {
    double acc[AUVSWARM_ETA1 - AUVSWARM_ETA0];
    for (c = 0; c < nc; ++c) acc[c] = y[i * nc + c];
    for (e = s->l_ptr[i]; e < s->l_ptr[i + 1]; ++e)
      for (c = 0; c < nc; ++c) acc[c] -= s->l_val[e] * y[s->l_col[e] * nc + c];
    for (c = 0; c < nc; ++c) y[i * nc + c] = acc[c];
  }
  for (i = n - 1; i >= 0; --i) {
    double acc[AUVSWARM_ETA1 - AUVSWARM_ETA0];
    for (c = 0; c < nc; ++c) acc[c] = y[i * nc + c];
    for (e = s->u_ptr[i]; e < s->u_ptr[i + 1]; ++e)
      for (c = 0; c < nc; ++c) acc[c] -= s->u_val[e] * y[s->u_col[e] * nc + c];
    for (c = 0; c < nc; ++c) y[i * nc + c] = acc[c] / s->u_diag[i];
  }
  for (i = 0; i < n; ++i) {
    if (ahead) auvswarm_solve_prefetch(k, c0, nc, i, 1);
    for (c = 0; c < nc; ++c)
      k[AUVSWARM_AT(AUVSWARM_NX, AUVSWARM_ETA0 + c0 + c, i)] = y[s->perm_c[i] * nc + c];
  }
}

/* the solve's two halves of the columns, for two threads (each column's arithmetic is
 * the same whoever solves it, and with whichever others) */
enum { AUVSWARM_HALF = (AUVSWARM_ETA1 - AUVSWARM_ETA0 + 1) / 2 };

typedef struct { const auvswarm_swarm* s; double* k; } auvswarm_solve_job;

static void auvswarm_solve_half(const void* ctx, casadi_int g) {
  const auvswarm_solve_job* j = (const auvswarm_solve_job*)ctx;
  if (g == 0) auvswarm_solve_cols(j->s, j->k, 0, AUVSWARM_HALF);
  else auvswarm_solve_cols(j->s, j->k, AUVSWARM_HALF, AUVSWARM_ETA1 - AUVSWARM_ETA0 - AUVSWARM_HALF);
}

/* the eta rows of the tiled k (NX rows) <- H^-1 (those rows): every column at once when
 * serial, in two halves shared with a helper thread otherwise (the solve is the step's
 * one serial stage: alone, it idled the other core for a tenth of the step at N = 10,000) */
static void auvswarm_solve(const auvswarm_swarm* s, double* k) {
  auvswarm_solve_job j = {s, k};
  if (!auvswarm_pool_of(s)) {
    auvswarm_solve_cols(s, k, 0, AUVSWARM_ETA1 - AUVSWARM_ETA0);
    return;
  }
  auvswarm_parallel(auvswarm_pool_of(s), 2, auvswarm_solve_half, &j);
}

/* the per-vehicle inputs (x, sums, b, t, lp, D_off, dist, prm) and their tiled rows */
static void auvswarm_inputs(const auvswarm_swarm* s, const double* x, const double* t,
                            const double** arg, casadi_int* rows) {
  casadi_int r, at = 0;
  const double* Y = auvswarm_w(s, W_Y);
  arg[0] = x; rows[0] = AUVSWARM_NX;
  for (r = 0; r < AUVSWARM_NSUMIN; ++r) {
    arg[1 + r] = Y + at * AUVSWARM_LANES; rows[1 + r] = AUVSWARM_NSUM;
    at += AUVSWARM_SUMROWS[r];
  }
  arg[AUVSWARM_NSUMIN + 1] = auvswarm_w(s, W_B); rows[AUVSWARM_NSUMIN + 1] = 1;
  arg[AUVSWARM_NSUMIN + 2] = t; rows[AUVSWARM_NSUMIN + 2] = 0;
  arg[AUVSWARM_NSUMIN + 3] = s->lp; rows[AUVSWARM_NSUMIN + 3] = 0;
  arg[AUVSWARM_NSUMIN + 4] = auvswarm_w(s, W_DOFF); rows[AUVSWARM_NSUMIN + 4] = 3;
  arg[AUVSWARM_NSUMIN + 5] = auvswarm_w(s, W_DIST); rows[AUVSWARM_NSUMIN + 5] = AUVSWARM_NDIST;
  arg[AUVSWARM_NSUMIN + 6] = s->prm; rows[AUVSWARM_NSUMIN + 6] = 0;
}

/* K_j <- dX/dt at RK4 stage j's state and time t: the neighbour sums (for j > 0 from
 * the rows of the stage state the edge term reads, k_proj_j into Z), the per-vehicle rate
 * (k_rate_j: the stage combination and the rate in one loop, from X and K_0..K_(j-1)),
 * then the coupling solve; K holds the NSTAGE rates, rows of NX * padded(n) each. The
 * last stage's loop also writes into Xs the rows of rk4 that need no solved rate (and of
 * its rate only the eta rows, all the solve and k_rk4_eta read). With O (stage 0 of a
 * logged step) the loop is k_rhs_out, which also writes the logged outputs at X into the
 * tiled O (NOUT rows): a log loop of its own, with its own sums, would compute the same
 * on the same inputs a second time. */
static void auvswarm_rate(const auvswarm_swarm* s, int j, const double* X, double* K,
                          double dt, double t, double* Xs, double* O) {
  casadi_int rows[AUVSWARM_MAXIN], vrows[AUVSWARM_NSUMIN + 7], zrows[1] = {AUVSWARM_NX};
  casadi_int krows[AUVSWARM_MAXOUT] = {AUVSWARM_NX, AUVSWARM_NX}, na = 0, i, at = 0;
  casadi_int np = auvswarm_padded(s->n), nres = j + 1 < AUVSWARM_NSTAGE ? 1 : 2;
  const double *arg[AUVSWARM_MAXIN], *varg[AUVSWARM_NSUMIN + 7];
  double *Z = auvswarm_w(s, W_Z), *res[AUVSWARM_MAXOUT] = {K + j * AUVSWARM_NX * np, Xs};
  arg[na] = X; rows[na++] = AUVSWARM_NX;          /* stage j's inputs: x, k1..kj, dt */
  for (i = 0; i < j; ++i) { arg[na] = K + i * AUVSWARM_NX * np; rows[na++] = AUVSWARM_NX; }
  if (j > 0) {
    arg[na] = &dt; rows[na++] = 0;
    auvswarm_tiles(s, AUVSWARM_PROJ[j], (int)na, arg, rows, 1, &Z, zrows);
  }
  auvswarm_sums(s, j > 0 ? Z : X, auvswarm_w(s, W_Y));
  auvswarm_inputs(s, X, &t, varg, vrows);
  for (i = 1; i < AUVSWARM_NSUMIN + 7; ++i) { arg[na] = varg[i]; rows[na++] = vrows[i]; }
  if (O && j == 0) {
    for (nres = 1; nres <= AUVSWARM_NOUTIN; ++nres) {
      res[nres] = O + at * AUVSWARM_LANES; krows[nres] = AUVSWARM_NOUT;
      at += AUVSWARM_OUTROWS[nres - 1];
    }
  }
  auvswarm_tiles(s, O && j == 0 ? k_rhs_out : AUVSWARM_RATE[j], (int)na, arg, rows, (int)nres,
                 res, krows);
  auvswarm_solve(s, res[0]);
}

#ifdef AUVSWARM_SAMPLED
/* the sensors' sample-and-hold, for a vehicle with sensors only (Vehicle.sample;
 * codegen/swarm_kernel.py defines AUVSWARM_SAMPLED and emits k_sample): after the RK4
 * combination (into Xs), k_sample resamples each follower's held measurements where a
 * sensor is due in (t, t + dt], from the noise rows of the step's dist, and writes the
 * state of the step's end into X (model/swarm.py, ``sampled``: no equation here). */
static void auvswarm_sample(const auvswarm_swarm* s, const double* Xs, double t, double dt,
                            double* X) {
  const double* arg[6] = {Xs, auvswarm_w(s, W_DIST), &t, &dt, s->lp, s->prm};
  casadi_int rows[6] = {AUVSWARM_NX, AUVSWARM_NDIST, 0, 0, 0, 0}, xrows[1] = {AUVSWARM_NX};
  double* res[1] = {X};
  auvswarm_tiles(s, k_sample, 6, arg, rows, 1, res, xrows);
}
#endif

/* one RK4 step of dt from t of the tiled state X into Xs (X itself: the last stage's
 * loop and k_rk4_eta write each element after their reads of it; for a vehicle with
 * sensors the other buffer, which k_sample reads): the buffer that holds the new state;
 * O: NULL, or the tiled buffer of the logged outputs at (X, t) (auvswarm_rate) */
static double* auvswarm_step(const auvswarm_swarm* s, double* X, double* Xs, double t,
                             double dt, double* O) {
  casadi_int j, np = auvswarm_padded(s->n), rows[AUVSWARM_NSTAGE + 2], xrows[1] = {AUVSWARM_NX};
  double* K = auvswarm_w(s, W_K);
  double ts[AUVSWARM_NSTAGE];
  const double* targ[2] = {&t, &dt};
  double* tres[1] = {ts};
  const double* arg[AUVSWARM_NSTAGE + 2];   /* rk4's: x, k1..kNSTAGE, dt */
  double* res[1] = {Xs};
  k_times(targ, tres);
  for (j = 0; j < AUVSWARM_NSTAGE; ++j) auvswarm_rate(s, (int)j, X, K, dt, ts[j], Xs, O);
  arg[0] = X; rows[0] = AUVSWARM_NX;
  for (j = 0; j < AUVSWARM_NSTAGE; ++j) {
    arg[1 + j] = K + j * AUVSWARM_NX * np; rows[1 + j] = AUVSWARM_NX;
  }
  arg[AUVSWARM_NSTAGE + 1] = &dt; rows[AUVSWARM_NSTAGE + 1] = 0;
  auvswarm_tiles(s, k_rk4_eta, AUVSWARM_NSTAGE + 2, arg, rows, 1, res, xrows);
#ifdef AUVSWARM_SAMPLED
  auvswarm_sample(s, Xs, t, dt, X);
  return X;
#else
  return Xs;
#endif
}

/* the tiled outputs O into the caller's out (NOUT x n), the leader's at t into lead */
static void auvswarm_logged(const auvswarm_swarm* s, const double* O, double t, double* out,
                            double* lead) {
  casadi_int r, at = 0;
  const double* larg[2] = {&t, s->lp};
  double* lres[AUVSWARM_NLEADIN];
  auvswarm_unpack_log(O, AUVSWARM_NOUT, s->n, out);
  for (r = 0; r < AUVSWARM_NLEADIN; ++r) { lres[r] = lead + at; at += AUVSWARM_LEADROWS[r]; }
  k_leader(larg, lres);
}

/* the logged outputs at the tiled state X and t into the caller's out (NOUT x n), lead,
 * without a step (a step's own log: auvswarm_step's O) */
static void auvswarm_log(const auvswarm_swarm* s, const double* X, double t, double* out,
                         double* lead) {
  casadi_int r, at = 0, rows[AUVSWARM_NSUMIN + 7], orows[AUVSWARM_NOUTIN];
  const double* arg[AUVSWARM_NSUMIN + 7];
  double *res[AUVSWARM_NOUTIN], *O = auvswarm_w(s, W_OUT);
  auvswarm_sums(s, X, auvswarm_w(s, W_Y));
  auvswarm_inputs(s, X, &t, arg, rows);
  for (r = 0; r < AUVSWARM_NOUTIN; ++r) {
    res[r] = O + at * AUVSWARM_LANES; orows[r] = AUVSWARM_NOUT; at += AUVSWARM_OUTROWS[r];
  }
  auvswarm_tiles(s, k_outputs, AUVSWARM_NSUMIN + 7, arg, rows, AUVSWARM_NOUTIN, res, orows);
  auvswarm_logged(s, O, t, out, lead);
}

static void auvswarm_begin(const auvswarm_swarm* s, const double* X) {
  auvswarm_pack(X, AUVSWARM_NX, s->n, auvswarm_w(s, W_XT));
  auvswarm_pack(s->D_off, 3, s->n, auvswarm_w(s, W_DOFF));
  auvswarm_pack(s->b, 1, s->n, auvswarm_w(s, W_B));
}

/* the logged outputs at (X, t): out (NOUT x n), lead (NLEAD) */
int auvswarm_outputs(const auvswarm_swarm* s, const double* X, double t, const double* dist,
                     double* out, double* lead) {
  auvswarm_begin(s, X);
  auvswarm_pack(dist, AUVSWARM_NDIST, s->n, auvswarm_w(s, W_DIST));
  auvswarm_log(s, auvswarm_w(s, W_XT), t, out, lead);
  return 0;
}

/* The adaptive choice of threads (s->tune; the results are the same bit for bit either
 * way: every follower's arithmetic is its own and the solve is serial). tune[0], tune[1]:
 * the last wall ns of a step serial and threaded (halved into the one before: a running
 * average), tune[2]: steps to the next probe of the mode not in use, tune[3]: the probe
 * period (doubled, to AUVSWARM_PROBE_MAX, each time the probe loses; back to
 * AUVSWARM_PROBE_MIN when it wins), tune[4], tune[5]: steps run serial and threaded. */
enum { AUVSWARM_NTUNE = 6, AUVSWARM_PROBE_MIN = 8, AUVSWARM_PROBE_MAX = 512,
       AUVSWARM_MIN_TILES = 16 };

static double auvswarm_clock(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

/* the threads of the next step: 1 or s->threads (1 below AUVSWARM_MIN_TILES tiles a
 * thread: measured, two threads lose at N = 600, 9 tiles, and win from N = 6,000) */
static casadi_int auvswarm_choose(const auvswarm_swarm* s, int* probe) {
  double* e = s->tune;
  int best;
  *probe = 0;
  if (!e || s->threads <= 1) return s->threads;
  if (auvswarm_padded(s->n) < AUVSWARM_MIN_TILES * AUVSWARM_TILE * s->threads) return 1;
  if (e[0] == 0.0 || e[1] == 0.0) return e[0] == 0.0 ? 1 : s->threads;   /* not yet timed */
  best = e[1] < e[0];
  if (--e[2] <= 0.0) { *probe = 1; return best ? 1 : s->threads; }
  return best ? s->threads : 1;
}

/* a step of `threads` took ns: the running averages and the next probe */
static void auvswarm_timed(const auvswarm_swarm* s, casadi_int threads, int probe, double ns) {
  double *e = s->tune, period;
  int k, before;
  if (!e || s->threads <= 1) return;
  k = threads > 1;
  before = e[1] < e[0];
  e[k] = e[k] == 0.0 ? ns : 0.5 * (e[k] + ns);
  e[4 + k] += 1.0;
  if (probe) {   /* a probe that changed the choice: probe often again, else less often */
    period = e[3] < AUVSWARM_PROBE_MIN ? AUVSWARM_PROBE_MIN : e[3];
    e[3] = (e[1] < e[0]) != before ? AUVSWARM_PROBE_MIN
           : fmin(2.0 * period, AUVSWARM_PROBE_MAX);
    e[2] = e[3];
  }
}

/* L logged intervals of m >= 1 steps from X (in place): at the start of interval l the
 * state goes to X_log + l NX n (unless X_log is NULL: no log), the outputs to
 * out + l NOUT n and lead + l NLEAD (computed by the interval's first step, which reads
 * the same state); step q of the block is at t[q] with the draw dist + row[q] NDIST n
 * (dist: draws of NDIST x n each, held over several steps, so a block passes each
 * once and a held draw is packed once, not once a step). */
int auvswarm_run(const auvswarm_swarm* s, double* X, const double* t, const double* dist,
                 const casadi_int* row, casadi_int L, casadi_int m, double dt, double* X_log,
                 double* out, double* lead) {
  casadi_int n = s->n, l, q, nd = AUVSWARM_NDIST * s->n, packed = -1;
  double *Xt = auvswarm_w(s, W_XT), *Xn = auvswarm_w(s, W_XS), *O = auvswarm_w(s, W_OUT);
  double *next, t0;
  auvswarm_swarm now = *s;   /* s with the threads of this step */
  int probe;
  auvswarm_begin(s, X);
  for (l = 0; l < L; ++l) {
    if (X_log) auvswarm_unpack_log(Xt, AUVSWARM_NX, n, X_log + l * AUVSWARM_NX * n);
    for (q = l * m; q < (l + 1) * m; ++q) {
      now.threads = auvswarm_choose(s, &probe);
      t0 = s->tune ? auvswarm_clock() : 0.0;
      if (row[q] != packed)
        auvswarm_pack(dist + (packed = row[q]) * nd, AUVSWARM_NDIST, n, auvswarm_w(s, W_DIST));
#ifdef AUVSWARM_SAMPLED
      next = auvswarm_step(&now, Xt, Xn, t[q], dt, X_log && q == l * m ? O : NULL);
#else   /* the new state over the old (k_rate of the last stage, k_rk4_eta in place) */
      next = auvswarm_step(&now, Xt, Xt, t[q], dt, X_log && q == l * m ? O : NULL);
#endif
      if (next != Xt) { Xn = Xt; Xt = next; }
      if (s->tune) auvswarm_timed(s, now.threads, probe, auvswarm_clock() - t0);
      if (X_log && q == l * m)
        auvswarm_logged(&now, O, t[q], out + l * AUVSWARM_NOUT * n, lead + l * AUVSWARM_NLEAD);
    }
  }
  auvswarm_unpack(Xt, AUVSWARM_NX, n, X);
  return 0;
}
