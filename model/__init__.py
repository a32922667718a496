"""The symbolic model: one CasADi definition per equation of the paper (docs/model.md).

In the paper's order:

- ``frames``: rotations and frames (Appendix A, Eqs. (4), (6), (17));
- ``vehicle``: the 5-DOF plant (Eqs. (1), (35), (36)) and the ocean current;
- ``leader``: the leader's path and its Serret-Frenet frame (Sec. VI, Eqs. (2), (3));
- ``observer``: the distributed observer of the leader (Eqs. (11), (12));
- ``eso``: the cascaded extended state observers (Eqs. (13)-(19));
- ``guidance``: the improved 3D line-of-sight guidance (Eqs. (20)-(26));
- ``command_filter``: the limited command filter the guidance's commands pass;
- ``controller``: the constrained dynamic controller and its compensators (Eqs. (26)-(32));
- ``protocol``: one follower, layer by layer (Methods 1 and 2); ``ablation``: Method 1
  less one layer; ``method3``: the centralized comparison;
- ``swarm``: N followers, their coupling and the RK4 step; ``kernels``: what is generated
  as C; ``params``: the flat parameter vector;
- ``onboard``, ``deployed_swarm``, ``startup``, ``recovery``, ``safety``: the swarm as
  deployed (one follower's program, the swarm over a tick, the launch's estimates,
  recovery from silence, the safety filter);
- ``vehicle6dof``, ``actuators``, ``sensors``: the 6-DOF truth plant;
- ``spec``, ``registry``: the extension points, method and vehicle descriptions and the one
  place they are registered;
- ``verification/``: the symbolic checks, a package nothing else here imports.
"""
