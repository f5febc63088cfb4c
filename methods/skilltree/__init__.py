"""SkillTree (Wen et al., AAAI 2025): a VQ skill codebook from the offline logs, a soft-decision-tree
high-level policy trained by KL-to-prior discrete SAC, and its CART distillation."""

from methods.skilltree import method  # noqa: F401
