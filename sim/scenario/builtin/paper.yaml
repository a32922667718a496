# Reference scenario: the paper's simulation (Sec. VI, Appendix G) with the values of
# shared/paper/setup.md. Every assumed value is marked "assumed" with its source.
name: paper
description: >-
  Sec. VI of Zhang et al.: one leader, six followers in a wedge, switching topologies
  G1-G2-G3 with 5 s dwell, Table I gains (look-ahead Delta_y = 20 as printed).

time:
  t_final: 100.0
  dt: 0.005             # project's choice (RK4); results checked against dt/2
  steady_window: [70.0, 100.0]   # "steady" = the paper's insets
seed: 1
positioning: global     # global | relative (Sec. III)

vehicle:                # assumed: Pettersen & Egeland 1999 family (setup.md)
  m11: 215.0
  m22: 265.0
  m33: 265.0
  m55: 80.0
  m66: 80.0
  d11: 70.0
  d22: 100.0
  d33: 100.0
  d55: 50.0
  d66: 50.0
  Gh: 36.26             # assumed: 1813 N x 0.02 m

limits:
  physical:             # Sec. VI; symmetric bounds; the plant saturates tau only
    u: 4.0
    v: 4.0
    w: 4.0
    q: 0.5
    r: 0.5
    tau: 800.0
  designed:             # Sec. VI "for safety considerations"
    u: 3.5
    q: 0.4
    r: 0.4
    tau: 700.0

leader:                 # Sec. VI: c0 + c1 t + a cos(omega t) + b sin(omega t) per axis
  omega: 0.1
  x: {offset: 0.0, rate: 0.5, cos: 0.2, sin: 0.0}
  y: {offset: 10.0, rate: 0.0, cos: 0.0, sin: 0.5}
  z: {offset: 5.0, rate: 0.0, cos: 0.6, sin: 0.0}

followers:              # Table II: initial [x, y, z, theta, psi] and offset d_i (inertial)
  - {initial: [1.0, 3.0, 0.0, -0.4, 0.3],   offset: [-2.598076211353316, 0.0, 1.5]}
  - {initial: [-4.0, 5.0, 4.0, 0.1, 0.5],   offset: [-2.598076211353316, 0.0, -1.5]}
  - {initial: [-10.0, 5.0, -2.0, 0.2, 0.0], offset: [-4.330127018922193, 0.0, 2.5]}
  - {initial: [-5.0, 0.0, 3.0, 0.3, -0.2],  offset: [-4.330127018922193, 0.0, -2.5]}
  - {initial: [0.0, 6.0, 1.0, 0.35, -0.4],  offset: [-6.06217782649107, 0.0, 3.5]}
  - {initial: [-7.0, 8.0, 7.0, 0.15, -0.3], offset: [-6.06217782649107, 0.0, -3.5]}

topology:               # assumed (setup.md): the paper's Fig. 3 is lost
  graphs:
    G1: {leader: [1],    edges: [[1, 2], [2, 3], [3, 4], [4, 5], [5, 6]]}
    G2: {leader: [2, 5], edges: [[1, 2], [2, 3], [1, 4], [4, 5], [5, 6]]}
    G3: {leader: [3, 4], edges: [[1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 1]]}
  schedule:             # sigma(t): each entry holds for its duration; the list repeats
    - {graph: G1, duration: 5.0}
    - {graph: G2, duration: 5.0}
    - {graph: G3, duration: 5.0}
  repeat: true
  dwell_min: 5.0        # the dwell time tau of Sec. II-A; every duration must be >= it

disturbance:            # assumed (setup.md): bounds +-0.2 read as 3 sigma
  sigma: 0.06666666666666667
  bound: 0.2
  rate_hz: 100.0

gains:                  # Table I unless marked
  observer:             # Eq. (12)
    K_eta: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
    beta_eta: 0.1
    sign_eps: 0.001     # project: sign(mu) smoothed as tanh(mu/eps); 0 = exact sign
  eso:                  # Eqs. (13), (14), (18); Table I's second "Kp1" read as Kp3
    kq: [60.0, 1200.0, 8000.0]
    kr: [60.0, 1200.0, 8000.0]
    Kp1: [60.0, 60.0, 60.0]
    Kp2: [400.0, 400.0, 400.0]
    Kp3: [1200.0, 1200.0, 1200.0]
    D_max: 5.0          # project: |D^| fed to Eq. (29) is clipped here (Assumption 1's bound)
  guidance:             # Eqs. (20)-(22)
    Delta_y: 20.0       # as printed; see paper-dy2
    U_eps: 0.05         # project: surge floor for alpha, beta and gamma = f/U
    gamma_max: 0.5      # project: |gamma| kept below 1 so Eq. (22) stays finite
  kinematic:            # Eq. (26)
    b_x: 0.2
    b_theta: 2.0
    b_psi: 2.0
  command_filter:       # project: 2nd-order magnitude/rate-limited filter (Farrell 2009)
    omega_n: 2.0
    zeta: 0.9
    rate: {u: 0.5, theta: 0.3, psi: 0.3}
    magnitude: {u: 4.0, theta: 1.0}
  dynamic:              # Eqs. (29)-(31)
    c_u: 1.0
    c_q: 2.0
    c_r: 2.0
    w1: 30.0
    w2: 50.0
    l1: 5.0
    l2: 5.0
  # a method's own gains: its section gains.<law>, defaults in its description
  # (Method.gains), e.g. gains.method3 (model/method3.py)
