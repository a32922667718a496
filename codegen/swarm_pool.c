/* ---- the driver's helper threads (hand-written; codegen/swarm_pool.c) ---------------
 * A loop over tiles shared with helper threads such that the caller never waits for a
 * helper that has not started. The tiles are cut into one contiguous range a thread,
 * the same ranges for every loop of the same length, so that a follower's tile is
 * worked by the same thread from loop to loop and its data stays in that core's
 * caches; a thread that has run out of its own range takes the others' tiles. At the
 * end the caller waits only for the tiles a helper has already taken (one at most
 * each): a helper the OS holds back (the other core busy) takes none, and the loop runs
 * at the caller's own speed; OpenMP's barrier instead waits for every thread to arrive.
 * Each range's counter holds the loop's number in its high 32 bits, so a late helper
 * can never take a tile of a later loop with an earlier loop's function. Which thread
 * ran a tile changes no result: a tile's arithmetic is its own. No equation here.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>

typedef void (*auvswarm_job)(const void* ctx, casadi_int tile);

enum { AUVSWARM_MAXHELP = 8 };

/* a range's counter, (epoch << 32) | the next tile of the range to take, alone in its
 * cache line (the threads take from their own counters without sharing a line) */
typedef struct { atomic_llong next; char pad[64 - sizeof(atomic_llong)]; } auvswarm_range;

typedef struct auvswarm_pool auvswarm_pool;

typedef struct { auvswarm_pool* p; int me; } auvswarm_helper_arg;

struct auvswarm_pool {
  auvswarm_range range[AUVSWARM_MAXHELP + 1];   /* thread k's: 0 the caller's, k > 0 a helper's */
  pthread_mutex_t mu;
  pthread_cond_t cv;
  atomic_llong epoch;       /* loops posted so far */
  atomic_llong done;        /* tiles of the current loop finished */
  auvswarm_job job;
  const void* ctx;
  casadi_int ntiles;
  int quit, nhelp;
  pthread_t help[AUVSWARM_MAXHELP];
  auvswarm_helper_arg arg[AUVSWARM_MAXHELP];
};

/* the first tile of thread k's range, of ntiles shared by threads */
static casadi_int auvswarm_first(casadi_int ntiles, int threads, int k) {
  return ntiles * k / threads;
}

/* take tiles of loop `epoch` from range k (its tiles up to `end`) until none is left */
static void auvswarm_take_range(auvswarm_pool* p, int k, casadi_int end, long long epoch,
                                auvswarm_job job, const void* ctx) {
  long long v = atomic_load(&p->range[k].next);
  while ((v >> 32) == epoch && (v & 0xffffffffLL) < end) {
    if (atomic_compare_exchange_weak(&p->range[k].next, &v, v + 1)) {
      job(ctx, (casadi_int)(v & 0xffffffffLL));
      atomic_fetch_add(&p->done, 1);
      v = atomic_load(&p->range[k].next);
    }
  }
}

/* thread `me`'s part of loop `epoch`: its own range, then the others' tiles left */
static void auvswarm_take(auvswarm_pool* p, int me, long long epoch, auvswarm_job job,
                          const void* ctx, casadi_int ntiles) {
  int threads = p->nhelp + 1, i, k;
  for (i = 0; i < threads; ++i) {
    k = (me + i) % threads;
    auvswarm_take_range(p, k, auvswarm_first(ntiles, threads, k + 1), epoch, job, ctx);
  }
}

static void* auvswarm_helper(void* arg) {
  auvswarm_pool* p = ((auvswarm_helper_arg*)arg)->p;
  int me = ((auvswarm_helper_arg*)arg)->me;
  long long seen = 0, spin;
  for (;;) {
    /* a short spin first: the next loop of a step usually follows within microseconds */
    for (spin = 0; spin < 4000 && atomic_load(&p->epoch) == seen; ++spin) {}
    pthread_mutex_lock(&p->mu);
    while (!p->quit && atomic_load(&p->epoch) == seen) pthread_cond_wait(&p->cv, &p->mu);
    if (p->quit) { pthread_mutex_unlock(&p->mu); return NULL; }
    seen = atomic_load(&p->epoch);
    auvswarm_job job = p->job;
    const void* ctx = p->ctx;
    casadi_int ntiles = p->ntiles;
    pthread_mutex_unlock(&p->mu);
    auvswarm_take(p, me, seen, job, ctx, ntiles);
  }
}

/* a pool of `helpers` threads (1..AUVSWARM_MAXHELP) besides the caller's, or NULL */
void* auvswarm_pool_new(casadi_int helpers) {
  auvswarm_pool* p = (auvswarm_pool*)calloc(1, sizeof(auvswarm_pool));
  if (!p || helpers < 1 || helpers > AUVSWARM_MAXHELP) { free(p); return NULL; }
  pthread_mutex_init(&p->mu, NULL);
  pthread_cond_init(&p->cv, NULL);
  for (p->nhelp = 0; p->nhelp < helpers; ++p->nhelp) {
    p->arg[p->nhelp].p = p;
    p->arg[p->nhelp].me = p->nhelp + 1;
    if (pthread_create(&p->help[p->nhelp], NULL, auvswarm_helper, &p->arg[p->nhelp]) != 0) break;
  }
  return p;
}

void auvswarm_pool_free(void* pool) {
  auvswarm_pool* p = (auvswarm_pool*)pool;
  int k;
  if (!p) return;
  pthread_mutex_lock(&p->mu);
  p->quit = 1;
  pthread_cond_broadcast(&p->cv);
  pthread_mutex_unlock(&p->mu);
  for (k = 0; k < p->nhelp; ++k) pthread_join(p->help[k], NULL);
  pthread_cond_destroy(&p->cv);
  pthread_mutex_destroy(&p->mu);
  free(p);
}

/* job(ctx, t) for t = 0..ntiles-1, shared with the pool's helpers (pool NULL: alone) */
static void auvswarm_parallel(void* pool, casadi_int ntiles, auvswarm_job job,
                              const void* ctx) {
  auvswarm_pool* p = (auvswarm_pool*)pool;
  long long epoch;
  casadi_int t;
  int k;
  if (!p || p->nhelp == 0 || ntiles < 2) {
    for (t = 0; t < ntiles; ++t) job(ctx, t);
    return;
  }
  pthread_mutex_lock(&p->mu);
  epoch = atomic_load(&p->epoch) + 1;
  p->job = job; p->ctx = ctx; p->ntiles = ntiles;
  atomic_store(&p->done, 0);
  for (k = 0; k <= p->nhelp; ++k)
    atomic_store(&p->range[k].next, (epoch << 32) | auvswarm_first(ntiles, p->nhelp + 1, k));
  atomic_store(&p->epoch, epoch);
  pthread_cond_broadcast(&p->cv);
  pthread_mutex_unlock(&p->mu);
  auvswarm_take(p, 0, epoch, job, ctx, ntiles);
  while (atomic_load(&p->done) < ntiles) {}   /* the helpers' last tiles: one each */
}
