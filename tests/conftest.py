"""Test configuration: a deterministic hypothesis profile and strict JAX dtypes."""

import os

import jax
from hypothesis import HealthCheck, settings

import collide  # noqa: F401  (enables float64 before any test builds an array)

settings.register_profile(
    "ci", deadline=None, derandomize=True, max_examples=60,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# As diffrax's test suite does: no silent dtype promotion in tests.
jax.config.update("jax_numpy_dtype_promotion", "strict")
