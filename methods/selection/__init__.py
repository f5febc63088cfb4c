"""The pure maths of E²DT's experience selection; imports nothing of methods/ outside this folder.

kdpp_greedy            greedy MAP k-DPP on L = Q^½ S Q^½ + λI (Chen et al. 2018), kernel columns on demand
joint_kernel           RBF similarity, L_Y submatrices, median-distance bandwidth σ
quality                q(w) = α·RTG-quantile + β·uncertainty + ζ·stage rarity
debiased_weights       debiased mixed replay: stratified batches and importance weights
selection_diagnostics  diversity, redundancy and stage histograms of a selected set
"""

from methods.selection import debiased_weights, joint_kernel, kdpp_greedy, quality, selection_diagnostics  # noqa: F401
