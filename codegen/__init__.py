"""Generated C kernels: sources (``generate``), compilation cache (``build``), ctypes
binding (``binding``) and the kernels a scenario needs (``targets``)."""
