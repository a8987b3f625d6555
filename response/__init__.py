"""Linear response of DFCN slabs (kernels, slow modes, peaks)."""
