"""Independent MuJoCo plant of a tractor-semitrailer (imports mujoco; tests/benchmarks only)."""
