import jax.numpy as jnp

import collide


def test_x64_enabled_on_import():
    import jax

    assert jax.config.jax_enable_x64
    assert jnp.asarray(1.0).dtype == jnp.float64
    assert jnp.zeros(3).dtype == jnp.float64


def test_public_surface():
    for name in collide.__all__:
        assert hasattr(collide, name), name
