"""The Decision Transformer learner shared by `dt`, `e2dt`, `e2dt-quality-only`,
`e2dt-diversity-only` and `relo` (they differ only in the experience sampler, methods/dt/sampling/).
Importing this package registers them."""

from methods.dt import method_dt, method_e2dt, method_e2dt_diversity_only, method_e2dt_quality_only, method_relo  # noqa: F401
