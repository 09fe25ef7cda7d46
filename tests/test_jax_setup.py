"""The XLA flags bayesjump sets before JAX's first computation."""

import os

from bayesjump import _jax


def test_ynn_fusions_off_for_the_pinned_jaxlib():
    assert _jax._xla_flags("", "0.12.1") == "--xla_cpu_experimental_ynn_fusion_type="
    flags = _jax._xla_flags("--xla_force_host_platform_device_count=4", "0.12.1")
    assert flags.split() == [
        "--xla_force_host_platform_device_count=4",
        "--xla_cpu_experimental_ynn_fusion_type=",
    ]


def test_user_setting_and_unknown_versions_left_alone():
    # a user's own choice wins
    mine = "--xla_cpu_experimental_ynn_fusion_type=dot"
    assert _jax._xla_flags(mine, "0.12.1") == mine
    # another jaxlib may not know the flag, and an unknown flag aborts XLA
    assert _jax._xla_flags("--foo=1", "0.13.0") == "--foo=1"
    assert _jax._xla_flags("", "0.11.9") == ""


def test_flag_is_in_this_process_environment():
    # importing bayesjump set it (the test environment pins jaxlib 0.12)
    import jaxlib

    if jaxlib.__version__.startswith("0.12."):
        assert "ynn_fusion_type" in os.environ.get("XLA_FLAGS", "")


def test_one_cpu_device_per_core_unless_the_user_set_a_count():
    assert _jax._with_cpu_devices("", 2) == "--xla_force_host_platform_device_count=2"
    assert _jax._with_cpu_devices("--a=1", 0) == "--a=1 --xla_force_host_platform_device_count=1"
    mine = "--xla_force_host_platform_device_count=4 --b=2"
    assert _jax._with_cpu_devices(mine, 16) == mine


def test_compile_clock_counts_a_compilation_and_not_a_cached_call():
    import jax
    import jax.numpy as jnp

    # a function and shape no other test compiles: its first call must compile
    f = jax.jit(lambda x: jnp.sin(x) * 3.0 + jnp.cumsum(x) ** 2)
    x = jnp.arange(1237.0)
    with _jax.CompileClock() as first:
        f(x).block_until_ready()
    assert first.count == 1 and first.seconds > 0.0
    with _jax.CompileClock() as again:  # the same shapes: the compiled code is reused
        f(x).block_until_ready()
    assert again.count == 0 and again.seconds == 0.0
