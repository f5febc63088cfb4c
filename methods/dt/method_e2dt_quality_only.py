"""E²DT ablation Quality-Only: top-k windows by q(w), no k-DPP; same mixed replay."""

from harness.registry import register_method
from methods.dt.sampling.quality_only import QualityOnlySampler
from methods.dt.training import DTFamilyMethod


@register_method("e2dt-quality-only")
class E2DTQualityOnlyMethod(DTFamilyMethod):
    sampler_cls = QualityOnlySampler
