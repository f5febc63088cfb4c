"""E²DT ablation Diversity-Only: k-DPP with q(w) constant (latent diversity only); same mixed replay."""

from harness.registry import register_method
from methods.dt.sampling.diversity_only import DiversityOnlySampler
from methods.dt.training import DTFamilyMethod


@register_method("e2dt-diversity-only")
class E2DTDiversityOnlyMethod(DTFamilyMethod):
    sampler_cls = DiversityOnlySampler
