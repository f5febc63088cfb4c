"""Methods: each module registers itself with harness.registry.register_method."""

from methods import bc, dt, her, maple, selection, skilltree, synther  # noqa: F401
