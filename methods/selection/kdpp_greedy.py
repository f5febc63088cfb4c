"""Greedy MAP selection of k items from the E²DT L-ensemble, without the N×N kernel.

The kernel (paper, Sec. "Constructing the Quality–Diversity Joint Kernel"):

    L = Q^½ S Q^½ + λI,   L_ij = √q_i · exp(-||z_i - z_j||² / σ²) · √q_j + λ·1{i=j},

with embeddings z ∈ R^{N×d}, quality q ∈ [0,1]^N (any q ≥ 0 works), bandwidth σ > 0 and
regulariser λ ≥ 0. Note L_ii = q_i + λ because S_ii = 1.

MAP k-DPP, greedily (Chen, Zhang & Zhou 2018, "Fast Greedy MAP Inference for Determinantal
Point Process"): keep, for every candidate i, the Cholesky coordinates c_i of L_{Y∪{i}}
against the selected set Y and the conditional variance (Schur complement)

    d_i² = L_ii − ||c_i||² = L_ii − L_iY L_YY⁻¹ L_Yi,

start with d_i² = L_ii, and at each step pick j = argmax_i d_i², then for all i

    e_i = (L_ji − <c_j, c_i>) / d_j,    c_i ← [c_i, e_i],    d_i² ← d_i² − e_i².

The gain of step t is log d_j² = log det L_{Y∪{j}} − log det L_Y, so log det L_Y is the sum
of the gains. Kernel columns L_{j·} are computed on demand from z and q (O(N d) each,
||z_j||² + ||z_i||² − 2 z_i·z_j via one mat-vec); memory is O(N k), never O(N²).

Two implementations, which select the same items (up to exact ties and, for float32,
near-exact ties):

* `greedy_kdpp_map_naive`: the algorithm above line by line, NumPy float64 (the reference).
* `greedy_kdpp_map`: the same greedy choices, computed in blocks and lazily (torch, float32
  by default). Two exact reformulations:

  1. Blocked updates. Write U for the upper-triangular Cholesky factor of L_YY (its column s
     is c_{j_s}). The rows t0..t−1 of every c_i follow from rows :t0 in one go,

         C[:, t0:t] = (L[:, Y[t0:t]] − C[:, :t0] · U[:t0, t0:t]) · U[t0:t, t0:t]⁻¹,

     which is Chen et al.'s recursion for b = t − t0 steps as matrix-matrix products (BLAS3)
     instead of b mat-vecs that each stream the whole N×t buffer from memory. Every
     `flush_every` steps all N candidates are brought up to date this way ("flush").
  2. Lazy argmax between flushes. d_i² never increases as Y grows (conditioning never
     increases a variance), so d_i² at the last flush is an upper bound now (Minoux's lazy
     greedy). Each step evaluates the exact d_i² only for the `candidate_block` candidates
     with the largest bounds (formula 1 on those rows); if the best of them beats every
     other bound it is the exact argmax, otherwise the block grows ×4, and if that would
     exceed a shortlist of the highest bounds, the step flushes instead (so flat pools
     degrade gracefully to the dense update).

  Small bookkeeping uses NumPy views of the torch buffers, so a step costs a handful of
  small dense products plus ~15 tensor calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from numpy.typing import ArrayLike

from methods.selection.joint_kernel import median_bandwidth

__all__ = ["KDPPSelection", "greedy_kdpp_map", "greedy_kdpp_map_naive", "median_bandwidth", "default_min_gain"]


@dataclass(frozen=True)
class KDPPSelection:
    """Result of a greedy k-DPP MAP selection.

    indices: int64 [n_selected], pool positions in selection order.
    gains:   float64 [n_selected], log d_j² at each step = log det L_{Y_t ∪ {j}} − log det L_{Y_t}.
    log_det: log det L_Y of the selected set (= gains.sum()).

    n_selected < k only when the selection stopped early because the best remaining d_j² was
    ≤ `min_gain` (possible only for λ ≈ 0, when the remaining candidates are spanned by Y).
    """

    indices: np.ndarray
    gains: np.ndarray
    log_det: float

    def __len__(self) -> int:
        return int(self.indices.shape[0])


def default_min_gain(max_diagonal: float, double_precision: bool) -> float:
    """Early-stop threshold on d_j²: 1e-10·max L_ii in float64, 1e-4·max L_ii in float32.

    Since d_i² ≥ λ in exact arithmetic, no early stop happens when λ exceeds this (e.g. the
    default λ = 1e-3 with q ≤ 1). The float32 threshold sits above float32's rounding noise
    on d² for items that Y already spans (up to ~1e-5 when ||z − z̄||²/σ² is large).
    """
    return (1e-10 if double_precision else 1e-4) * max(float(max_diagonal), 1e-30)


def _validate(z: np.ndarray, q: np.ndarray, k: int, sigma: float, lam: float) -> None:
    if z.ndim != 2:
        raise ValueError(f"z must be a 2-D array [N, d] of embeddings, got shape {tuple(z.shape)}")
    n = z.shape[0]
    if q.shape != (n,):
        raise ValueError(f"q must have shape ({n},) to match z, got {tuple(q.shape)}")
    if not (isinstance(k, int | np.integer) and 0 <= k <= n):
        raise ValueError(f"k must be an integer in [0, N={n}], got {k!r}")
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a finite positive bandwidth, got {sigma!r}")
    if not (math.isfinite(lam) and lam >= 0):
        raise ValueError(f"lam must be finite and >= 0, got {lam!r}")
    if not np.all(np.isfinite(z)):
        raise ValueError("z contains NaN or inf")
    if not np.all(np.isfinite(q)) or (n and q.min() < 0):
        raise ValueError(f"q must be finite and >= 0, got min {q.min() if n else None!r}")


def _finish(indices: list[int] | np.ndarray, gains: list[float] | np.ndarray) -> KDPPSelection:
    idx = np.asarray(indices, dtype=np.int64)
    g = np.asarray(gains, dtype=np.float64)
    return KDPPSelection(indices=idx, gains=g, log_det=float(g.sum()))


def greedy_kdpp_map_naive(z: ArrayLike, q: ArrayLike, k: int, sigma: float, lam: float, *, min_gain: float | None = None) -> KDPPSelection:
    """Reference greedy MAP k-DPP (Chen et al. 2018), NumPy float64, kernel columns on demand.

    Straight transcription of the update in the module docstring: a k×N coordinate buffer,
    one kernel column L_{j·} (O(N d)) and one mat-vec against the previous rows (O(t N)) per
    step, O(k² N + k N d) time in total. Ties in argmax go to the smallest index. Stops early
    when the best d_j² ≤ `min_gain` (default `default_min_gain(max L_ii, float64)`).
    """
    z = np.ascontiguousarray(np.asarray(z, dtype=np.float64))
    q = np.asarray(q, dtype=np.float64)
    sigma, lam = float(sigma), float(lam)
    _validate(z, q, k, sigma, lam)
    n = z.shape[0]
    if k == 0:
        return _finish([], [])
    inv_sigma2 = 1.0 / (sigma * sigma)
    sq_norm = np.einsum("ij,ij->i", z, z)
    sqrt_q = np.sqrt(q)
    d2 = q + lam
    tiny = default_min_gain(float(d2.max()), True) if min_gain is None else float(min_gain)
    coords = np.zeros((k, n))
    selected: list[int] = []
    gains: list[float] = []
    for t in range(k):
        j = int(np.argmax(d2))
        if not d2[j] > tiny:
            break
        selected.append(j)
        gains.append(math.log(d2[j]))
        if t == k - 1:
            break
        sq_dist = np.maximum(sq_norm[j] + sq_norm - 2.0 * (z @ z[j]), 0.0)
        column = sqrt_q[j] * sqrt_q * np.exp(-sq_dist * inv_sigma2)
        column[j] += lam
        e = (column - coords[:t, j] @ coords[:t]) / math.sqrt(d2[j])
        coords[t] = e
        d2 -= e * e
        d2[j] = -np.inf
    return _finish(selected, gains)


def _as_cpu_tensor(x: ArrayLike, dtype: torch.dtype, center: bool = False) -> torch.Tensor:
    """x as a contiguous CPU tensor of `dtype`; `center` subtracts the column means (accumulated in float64)."""
    t = x.detach().to(device="cpu") if isinstance(x, torch.Tensor) else torch.as_tensor(np.asarray(x))
    if t.dtype != dtype:
        t = t.to(dtype)
    if center and t.ndim == 2 and t.shape[0] > 0:
        t = t - t.mean(dim=0, keepdim=True, dtype=torch.float64).to(dtype)
    return t.contiguous()


class _BlockedLazyGreedyKDPP:
    """State of `greedy_kdpp_map`; see the module docstring for the maths.

    Invariants (t = number selected, t0 = last flush, t0 ≤ t < t0 + flush_every):
      coords[i, :t0]   exact Cholesky coordinates c_i of every candidate i against Y[:t0];
      d2_start[i]      exact d_i² at row t0 (-inf once i is selected): an upper bound now;
      short_idx        the candidates with the largest d2_start at the last flush (a shortlist);
      short_bound[p]   upper bound on the current d² of short_idx[p] (exact if refreshed at t);
      outside_max      the largest d2_start not on the shortlist (bounds every other candidate);
      ut[s, :s+1]      = c_{j_s}: the rows of Uᵀ, U the upper Cholesky factor of L_YY;
      v_block          = U[t0:t, t0:t]⁻¹ (the only part of U⁻¹ that is ever needed).
    Kernel entries come from one GEMM on augmented features (w = √2/σ, h_i = max(½ log q_i, -40)):
      [w z_i, a_i, 1]·[w z_j, 1, a_j] = -||z_i - z_j||²/σ² + h_i + h_j,  a_i = h_i - ||z_i||²/σ²,
    then exp(·) = √q_i S_ij √q_j (the exponent is clamped at -80 to stay clear of denormals).
    Small bookkeeping goes through NumPy views of the torch buffers (no per-call dispatch).
    """

    def __init__(self, z: torch.Tensor, q: torch.Tensor, k: int, sigma: float, lam: float, flush_every: int, candidate_block: int, shortlist: int) -> None:
        n, d, dtype = z.shape[0], z.shape[1], z.dtype
        self.n, self.k = n, k
        flush_every = min(flush_every, k)  # a block never spans more than the k steps
        self.flush_every, self.candidate_block, self.shortlist = flush_every, candidate_block, shortlist
        half_log_q = (0.5 * torch.log(q.to(torch.float64))).clamp(min=-40.0).to(dtype)
        a = half_log_q - (z * z).sum(1) / (sigma * sigma)
        ones = torch.ones(n, 1, dtype=dtype)
        scaled = z * (math.sqrt(2.0) / sigma)
        self.row_features = torch.cat([scaled, a[:, None], ones], dim=1)
        self.col_features = torch.cat([scaled, ones, a[:, None]], dim=1)
        self.coords = torch.empty((n, k), dtype=dtype)
        self.ut = torch.zeros((k, k), dtype=dtype)
        self.v_block = torch.zeros((flush_every, flush_every), dtype=dtype)
        self.chosen_features = torch.empty((k, d + 2), dtype=dtype)
        self.d2_start = q + lam
        self.selected = torch.zeros(n, dtype=torch.bool)
        self.t0 = 0
        self.next_block = candidate_block
        # NumPy views (shared memory) for cheap scalar and small-vector work
        self.coords_np, self.ut_np, self.v_np = self.coords.numpy(), self.ut.numpy(), self.v_block.numpy()
        self.chosen_features_np, self.col_features_np = self.chosen_features.numpy(), self.col_features.numpy()
        self.row_features_np = self.row_features.numpy()
        self.d2_np, self.selected_np = self.d2_start.numpy(), self.selected.numpy()
        self.build_shortlist(n_alive=n)
        self.picked_tail: np.ndarray | None = None
        self.picked_slot = -1

    def build_shortlist(self, n_alive: int) -> None:
        size = min(self.shortlist, n_alive)
        values, idx = torch.topk(self.d2_start, min(size + 1, self.n))
        self.short_idx_np = idx[:size].numpy().copy()
        self.short_bound = values[:size].clone()
        self.short_bound_np = self.short_bound.numpy()
        self.short_d2_np = self.short_bound_np.copy()
        self.outside_max = float(values[size]) if size < n_alive else -math.inf

    def residual_block(self, rows: np.ndarray | None, t: int) -> torch.Tensor:
        """L[rows, Y[t0:t]] - C[rows, :t0] U[:t0, t0:t] (rows=None: all candidates; λ omitted, rows ∉ Y)."""
        t0 = self.t0
        feats = self.row_features if rows is None else torch.from_numpy(self.row_features_np[rows])
        block = (feats @ self.chosen_features[t0:t].T).clamp_(min=-80.0).exp_()
        if t0 > 0:
            head = self.coords[:, :t0] if rows is None else torch.from_numpy(self.coords_np[rows, :t0])
            block.addmm_(head, self.ut[t0:t, :t0].T, alpha=-1.0)
        return block

    def new_coordinates(self, rows: np.ndarray, t: int) -> torch.Tensor:
        """C[rows, t0:t] = (L[rows, Y[t0:t]] - C[rows, :t0] U[:t0, t0:t]) · U[t0:t, t0:t]⁻¹."""
        return self.residual_block(rows, t) @ self.v_block[: t - self.t0, : t - self.t0]

    def flush(self, t: int) -> None:
        """Bring every candidate to row t (one blocked Chen et al. update); rebuild the shortlist."""
        if t > self.t0:
            residual = self.residual_block(None, t)
            new = self.coords[:, self.t0 : t]
            new.addmm_(residual, self.v_block[: t - self.t0, : t - self.t0], beta=0.0)  # written in place
            self.d2_start.sub_((new * new).sum(1)).masked_fill_(self.selected, -math.inf)
            self.t0 = t
            self.v_block.zero_()
        self.build_shortlist(n_alive=self.n - t)

    def best_candidate(self, t: int) -> tuple[int, float]:
        """The exact argmax_i d_i² over unselected i at step t (ties: smallest index)."""
        if t - self.t0 >= self.flush_every:
            self.flush(t)
        m = self.next_block
        self.picked_tail = None
        while t > self.t0:
            n_short = self.short_idx_np.shape[0]
            if m + 1 + (t - self.t0) > n_short:  # bounds too flat for the shortlist: dense update now
                self.shortlist = min(2 * self.shortlist, self.n) if n_short == self.shortlist else self.shortlist
                self.flush(t)
                break
            top_values, top_slots = torch.topk(self.short_bound, m + 1)
            slots = top_slots.numpy()[:m]
            rows = self.short_idx_np[slots]
            new = self.new_coordinates(rows, t).numpy()
            values = self.short_d2_np[slots] - np.einsum("ij,ij->i", new, new)
            self.short_bound_np[slots] = values
            a = int(np.argmax(values))
            best = float(values[a])
            threshold = float(top_values.numpy()[m])
            if best > max(threshold, self.outside_max):  # beats every other upper bound: exact argmax
                ties = np.flatnonzero(values == best)
                if ties.size > 1:
                    a = int(ties[np.argmin(rows[ties])])
                self.next_block = max(self.candidate_block, m // 2)
                self.picked_tail = new[a]
                self.picked_slot = int(slots[a])
                return int(rows[a]), best
            if best <= self.outside_max and threshold < best:  # the shortlist is too short
                self.shortlist = min(2 * self.shortlist, self.n)
                self.flush(t)
                break
            m *= 4
        self.next_block = max(self.candidate_block, m // 2)
        j = int(np.argmax(self.d2_np))
        return j, float(self.d2_np[j])

    def select(self, j: int, d2: float, t: int) -> None:
        """Add j as the t-th selected item: extend Uᵀ and U[t0:, t0:]⁻¹, and retire j."""
        t0, s, d = self.t0, t - self.t0, math.sqrt(d2)
        ut, v = self.ut_np, self.v_np
        ut[t, :t0] = self.coords_np[j, :t0]
        if s > 0:
            tail = self.picked_tail
            assert tail is not None
            ut[t, t0:t] = tail
            v[:s, s] = (v[:s, :s] @ tail) * (-1.0 / d)
            self.short_bound_np[self.picked_slot] = -math.inf
        else:
            slot = np.flatnonzero(self.short_idx_np == j)
            self.short_bound_np[slot] = -math.inf
        ut[t, t] = d
        v[s, s] = 1.0 / d
        self.chosen_features_np[t] = self.col_features_np[j]
        self.selected_np[j] = True
        self.d2_np[j] = -math.inf


def greedy_kdpp_map(
    z: ArrayLike | torch.Tensor,
    q: ArrayLike | torch.Tensor,
    k: int,
    sigma: float,
    lam: float,
    *,
    dtype: torch.dtype = torch.float32,
    flush_every: int = 32,
    candidate_block: int = 16,
    shortlist: int = 1024,
    min_gain: float | None = None,
) -> KDPPSelection:
    """Greedy MAP k-DPP on L = Q^½ S Q^½ + λI: the fast path (same picks as the naive one).

    Blocked lazy evaluation of Chen et al.'s greedy on the CPU with torch (module docstring):
    every `flush_every` steps all candidates are brought up to date with one blocked update
    (matrix-matrix products instead of one mat-vec per step); in between, each step refreshes
    only the `candidate_block` (growing ×4 if needed) candidates with the largest upper bounds
    and certifies the argmax against the bounds of the rest. Inputs may be NumPy arrays or
    torch tensors (any device; copied to the CPU in `dtype`, z centred by its column means,
    which leaves every distance unchanged and keeps float32 cancellation small). Uses torch's
    current thread count (run parallel workers with one thread each: many small products per
    step make oversubscribed cores very slow). Memory: the N×k coordinate buffer, a k×k
    triangular factor, two N×(d+2) feature copies, N×flush_every temporaries and O(N)
    vectors: O(N (k + d) + k²), never N×N (≈ 65 MiB for N=10k, k=1k, d=128).

    float32 agrees with the float64 reference except where two candidates' d_i² are within
    float32 rounding (~1e-6 relative); pass dtype=torch.float64 for reference-grade picks,
    and prefer λ ≳ 1e-4 in float32 for pools with near-duplicate windows. Stops early when the
    best d_j² ≤ `min_gain` (default `default_min_gain(max L_ii, dtype == float64)`).
    """
    if dtype not in (torch.float32, torch.float64):
        raise ValueError(f"dtype must be torch.float32 or torch.float64, got {dtype}")
    z_t = _as_cpu_tensor(z, dtype, center=True)  # distances are translation invariant; centring keeps ||z||² small
    q_t = _as_cpu_tensor(q, dtype)
    sigma, lam = float(sigma), float(lam)
    _validate(z_t.numpy(), q_t.numpy(), k, sigma, lam)
    if min(flush_every, candidate_block, shortlist) < 1:
        raise ValueError(f"flush_every, candidate_block and shortlist must be >= 1, got {flush_every}, {candidate_block}, {shortlist}")
    if k == 0:
        return _finish([], [])
    state = _BlockedLazyGreedyKDPP(z_t, q_t, int(k), sigma, lam, int(flush_every), int(candidate_block), int(shortlist))
    del z_t  # the state keeps only the augmented features
    tiny = default_min_gain(float(state.d2_start.max()), dtype == torch.float64) if min_gain is None else float(min_gain)
    indices = np.empty(k, dtype=np.int64)
    gains = np.empty(k, dtype=np.float64)
    n_selected = 0
    for t in range(k):
        j, d2 = state.best_candidate(t)
        if not d2 > tiny:
            break
        indices[t], gains[t] = j, math.log(d2)
        n_selected = t + 1
        if t < k - 1:
            state.select(j, d2, t)
    return _finish(indices[:n_selected], gains[:n_selected])
