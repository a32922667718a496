/* auvswarm kernel swarm_method1: generated, do not edit.
 * model content hash: sha256:90bef80ca5b097aaa29e90d4e0d6546dccb2c8c795d3c8420ef81225303200ef
 * made by: auvswarm codegen [SCENARIO]  (or: make generate)
 * parameters: law = method1, layout = soa; functions: rhs, outputs, leader, edge, stage1, stage2, stage3, times, rk4
 * CasADi 3.8.2
 */
/* swarm_method1: see swarm_method1.c and codegen/swarm_driver.c */
#ifndef casadi_int
#define casadi_int long long int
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
casadi_int auvswarm_work(casadi_int n);
const char* auvswarm_meta(void);
void* auvswarm_pool_new(casadi_int helpers);
void auvswarm_pool_free(void* pool);
int auvswarm_outputs(const auvswarm_swarm* s, const double* X, double t, const double* dist, double* out, double* lead);
int auvswarm_run(const auvswarm_swarm* s, double* X, const double* t, const double* dist, const casadi_int* row, casadi_int L, casadi_int m, double dt, double* X_log, double* out, double* lead);
