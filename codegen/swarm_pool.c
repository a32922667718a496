/* ---- the driver's helper threads (hand-written; codegen/swarm_pool.c) ---------------
 * A loop over tiles shared with helper threads such that the caller never waits for a
 * helper that has not started: the caller posts the loop, takes tiles itself from one
 * atomic counter, and at the end waits only for the tiles a helper has already taken
 * (one at most each). A helper the OS holds back (the other core busy) takes none, and
 * the loop runs at the caller's own speed; OpenMP's barrier instead waits for every
 * thread to arrive. The counter holds the loop's number in its high 32 bits, so a late
 * helper can never take a tile of a later loop with an earlier loop's function. Which
 * thread ran a tile changes no result: a tile's arithmetic is its own. No equation here.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>

typedef void (*auvswarm_job)(const void* ctx, casadi_int tile);

typedef struct {
  pthread_mutex_t mu;
  pthread_cond_t cv;
  atomic_llong epoch;       /* loops posted so far */
  atomic_llong next;        /* (epoch << 32) | the next tile to take */
  atomic_llong done;        /* tiles of the current loop finished */
  auvswarm_job job;
  const void* ctx;
  casadi_int ntiles;
  int quit, nhelp;
  pthread_t help[8];
} auvswarm_pool;

/* take tiles of loop `epoch` until none is left; returns how many this thread ran */
static void auvswarm_take(auvswarm_pool* p, long long epoch, auvswarm_job job,
                          const void* ctx, casadi_int ntiles) {
  long long v = atomic_load(&p->next);
  while ((v >> 32) == epoch && (v & 0xffffffffLL) < ntiles) {
    if (atomic_compare_exchange_weak(&p->next, &v, v + 1)) {
      job(ctx, (casadi_int)(v & 0xffffffffLL));
      atomic_fetch_add(&p->done, 1);
      v = atomic_load(&p->next);
    }
  }
}

static void* auvswarm_helper(void* arg) {
  auvswarm_pool* p = (auvswarm_pool*)arg;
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
    auvswarm_take(p, seen, job, ctx, ntiles);
  }
}

/* a pool of `helpers` threads (1..8) besides the caller's, or NULL */
void* auvswarm_pool_new(casadi_int helpers) {
  auvswarm_pool* p = (auvswarm_pool*)calloc(1, sizeof(auvswarm_pool));
  if (!p || helpers < 1 || helpers > 8) { free(p); return NULL; }
  pthread_mutex_init(&p->mu, NULL);
  pthread_cond_init(&p->cv, NULL);
  for (p->nhelp = 0; p->nhelp < helpers; ++p->nhelp)
    if (pthread_create(&p->help[p->nhelp], NULL, auvswarm_helper, p) != 0) break;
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
  if (!p || p->nhelp == 0 || ntiles < 2) {
    for (t = 0; t < ntiles; ++t) job(ctx, t);
    return;
  }
  pthread_mutex_lock(&p->mu);
  epoch = atomic_load(&p->epoch) + 1;
  p->job = job; p->ctx = ctx; p->ntiles = ntiles;
  atomic_store(&p->done, 0);
  atomic_store(&p->next, epoch << 32);
  atomic_store(&p->epoch, epoch);
  pthread_cond_broadcast(&p->cv);
  pthread_mutex_unlock(&p->mu);
  auvswarm_take(p, epoch, job, ctx, ntiles);
  while (atomic_load(&p->done) < ntiles) {}   /* the helpers' last tiles: one each */
}
