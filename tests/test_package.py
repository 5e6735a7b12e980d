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


def _fresh(code):
    """The last line a fresh interpreter prints for ``code`` (JAX_ENABLE_X64 unset)."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.splitlines()[-1]


def test_x64_whether_jax_is_imported_before_or_after_collide():
    # collide imports jax only where it is used; x64 must hold in both orders
    check = "import jax.numpy as jnp; print(jax.config.jax_enable_x64, jnp.zeros(2).dtype)"
    assert _fresh("import collide, jax; " + check) == "True float64"
    assert _fresh("import jax; import collide; " + check) == "True float64"
    assert _fresh("import jax; print(jax.config.jax_enable_x64)") == "False"  # (the control)


def test_a_dem_run_imports_neither_jax_nor_sympy():
    code = ("import sys\n"
            "from collide.dem import advance, chute_scene, initial_state, suggest_timestep\n"
            "s = chute_scene(n_particles=30, length=1.0)\n"
            "advance(s, initial_state(s), 2, suggest_timestep(s))\n"
            "import collide; collide.restitution(0.1)\n"
            "print(sorted(m for m in ('jax', 'sympy', 'diffrax') if m in sys.modules))")
    assert _fresh(code) == "[]"
    # and the derivations load on first use
    assert _fresh("import collide; collide.symbolic.b_expr; import sys; "
                  "print('sympy' in sys.modules)") == "True"
