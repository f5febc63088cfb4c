"""E²DT: the DT learner with DT-guided k-DPP experience selection and debiased mixed replay."""

from harness.registry import register_method
from methods.dt.sampling.e2dt_sampler import E2DTSampler
from methods.dt.training import DTFamilyMethod


@register_method("e2dt")
class E2DTMethod(DTFamilyMethod):
    sampler_cls = E2DTSampler
