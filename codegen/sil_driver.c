/* The deployed swarm's blocks as loops over the followers (codegen/deployed_soa.py).

   Generic: the including file defines the sizes (SIL_*), the input and output indices,
   the loops k_follower (one follower's tick, codegen/soa.py, structure of arrays with
   row stride SIL_S), k_message and k_leader. A block of L ticks takes CasADi's
   arguments (column-major, one column a follower) and returns CasADi's results; inside
   it, each group of SIL_N followers is held as structure of arrays in its own slice of
   the work vector w: its state, receive buffer, offsets and fault input copied in once
   a block, each tick's disturbances copied in and its state and logs copied out. The
   lanes past the group's last follower hold copies of it (finite values, never copied
   out). */

/* src: `rows` × n, column-major; dst: rows × SIL_S, element (r, v) at r * SIL_S + v. */
static void sil_in(const double* restrict src, casadi_int rows, casadi_int n,
                   casadi_int s, double* restrict dst) {
  for (casadi_int r = 0; r < rows; ++r)
    for (casadi_int v = 0; v < s; ++v)
      dst[r * s + v] = src[(v < n ? v : n - 1) * rows + r];
}

static void sil_out(const double* restrict src, casadi_int rows, casadi_int n,
                    casadi_int s, double* restrict dst) {
  for (casadi_int v = 0; v < n; ++v)
    for (casadi_int r = 0; r < rows; ++r)
      dst[v * rows + r] = src[r * s + v];
}

/* Group g's L ticks; w: the group's slice (SIL_GROUP_WORK doubles). */
static void sil_group(const double** arg, double** res, double* w, casadi_int L,
                      casadi_int g) {
  const casadi_int n = SIL_N, s = SIL_S;
  double* x0 = w;
  double* x1 = x0 + SIL_NX * s;
  double* rx = x1 + SIL_NX * s;
  double* d_off = rx + SIL_NRX * s;
  double* dist = d_off + 3 * s;
  double* logs = dist + SIL_NDM * s;
  double* fault = logs + SIL_NLOG * s;
  sil_in(arg[SIL_IN_X] + g * n * SIL_NX, SIL_NX, n, s, x0);
  sil_in(arg[SIL_IN_RX] + g * n * SIL_NRX, SIL_NRX, n, s, rx);
  sil_in(arg[SIL_IN_DOFF] + g * n * 3, 3, n, s, d_off);
#if SIL_NFAULT > 0
  sil_in(arg[SIL_IN_FAULT] + g * n * SIL_NFAULT, SIL_NFAULT, n, s, fault);
#endif
  for (casadi_int l = 0; l < L; ++l) {
    const casadi_int col = (g * L + l) * n;   /* the tick's first column of the group */
    sil_in(arg[SIL_IN_DIST] + col * SIL_NDM, SIL_NDM, n, s, dist);
    const double* a[SIL_NIN];
    double* r[1 + SIL_NLOGIN];
    for (int i = 0; i < SIL_NIN; ++i) a[i] = arg[i];
    a[SIL_IN_X] = x0;
    a[SIL_IN_RX] = rx;
    a[SIL_IN_DOFF] = d_off;
    a[SIL_IN_DIST] = dist;
    a[SIL_IN_T] = arg[SIL_IN_T] + l;
#if SIL_NFAULT > 0
    a[SIL_IN_FAULT] = fault;
#endif
    r[0] = x1;
    for (int k = 0, off = 0; k < SIL_NLOGIN; off += SIL_LOGROWS[k] * s, ++k) r[1 + k] = logs + off;
    k_follower(s, s, a, r);
    sil_out(x1, SIL_NX, n, s, res[0] + col * SIL_NX);
    for (int k = 0; k < SIL_NLOGIN; ++k)
      sil_out(r[1 + k], SIL_LOGROWS[k], n, s, res[SIL_LOGOUT[k]] + col * SIL_LOGROWS[k]);
    double* swap = x0;
    x0 = x1;
    x1 = swap;
  }
  (void)fault;
}

/* How many ticks a block of L runs: those of its times t before the first NaN (all L where
   none), so that a stretch shorter than L runs in the buffers of L, its outputs in the
   layout of a block of that length and the columns past them left as they were. */
static casadi_int sil_ticks(const double* t, casadi_int L) {
  casadi_int l = 0;
  while (l < L && t[l] == t[l]) ++l;
  return l;
}

/* The ticks of every group (sil_ticks), then the leader's outputs of each tick (the same
   in every group). */
static int sil_block(const double** arg, double** res, double* w, casadi_int L) {
  L = sil_ticks(arg[SIL_IN_T], L);
#if SIL_K > 1
  #pragma omp parallel for num_threads(SIL_K) schedule(static)
#endif
  for (casadi_int g = 0; g < SIL_K; ++g) sil_group(arg, res, w + g * SIL_GROUP_WORK, L, g);
  for (casadi_int l = 0; l < L; ++l) {
    const double* a[2] = {arg[SIL_IN_T] + l, arg[SIL_IN_LP]};
    double* r[2] = {res[SIL_OUT_P0] + 3 * l, res[SIL_OUT_S0] + 3 * l};
    k_leader(a, r);
  }
  return 0;
}

#ifdef SIL_MESSAGE
/* The messages of all SIL_K · SIL_N followers, one pass (w: SIL_MESSAGE_WORK doubles). */
static int sil_message(const double** arg, double** res, double* w) {
  const casadi_int n = SIL_K * SIL_N, s = SIL_S_ALL;
  double* x = w;
  double* rx = x + SIL_NX * s;
  double* d_off = rx + SIL_NRX * s;
  double* msg = d_off + 3 * s;
  sil_in(arg[SIL_MIN_X], SIL_NX, n, s, x);
  sil_in(arg[SIL_MIN_RX], SIL_NRX, n, s, rx);
  sil_in(arg[SIL_MIN_DOFF], 3, n, s, d_off);
  const double* a[SIL_MNIN];
  for (int i = 0; i < SIL_MNIN; ++i) a[i] = arg[i];
  a[SIL_MIN_X] = x;
  a[SIL_MIN_RX] = rx;
  a[SIL_MIN_DOFF] = d_off;
  double* r[1] = {msg};
  k_message(s, s, a, r);
  sil_out(msg, SIL_NMSG, n, s, res[0]);
  return 0;
}
#endif
