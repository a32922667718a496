"""Turning model/ functions into C, compiling it, loading it.

- ``generate.py``: a kernel's C sources, deterministic and stamped with their content hash;
- ``soa.py``, ``swarm_kernel.py``: per-vehicle loops over the swarm and the kernel they make,
  with the hand-written driver ``swarm_driver.c`` and its threads ``swarm_pool.c``;
  ``schedule.py``: a loop body's statements ordered by their math calls (fewer spills);
- ``deployed_kernels.py``: the kernels of the swarm as deployed (onboard programs, plant steps);
  ``deployed_soa.py`` with the driver ``sil_driver.c``: its blocks of ticks as vectorized
  loops over the followers, in groups that share out among threads;
- ``build.py``: compiling into a cache keyed by content; ``recipe.py``: finding a cached
  library before generating its source; ``lu_cache.py``: the cached LU factors of H_σ;
- ``binding.py``, ``swarm_binding.py``: thin ctypes bindings to the compiled kernels;
- ``calibrate.py``: the measured cost of each class of operation, for the roofline.
"""
