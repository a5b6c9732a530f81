"""The fixed sparsity pattern of an element group, computed once, and assembly into it (beams and tets alike).

An element group's matrices (M, K0, the tangents K and C, and the integrator's Newton matrix) all live in one
CSR pattern: the union of its elements' DOF blocks, rows sorted, explicit zeros kept.  ``scatter`` maps every
entry of every element matrix to its position in the pattern's data array, so an assembly only adds numbers into
a preallocated data array (in the element kernels themselves) and a linear combination of matrices is a linear
combination of data arrays.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Pattern:
    """CSR pattern of the element DOF map ``dofs`` (E, k) on ``ndof`` DOFs.

    Attributes: ndof, nnz, indptr (ndof + 1,) and indices (nnz,) int32 (sorted per row), scatter (E, k, k)
    int32 (data position of element entry (e, i, j): row dofs[e, i], column dofs[e, j]), dofs (E, k) int64.
    """

    def __init__(self, dofs: np.ndarray, ndof: int) -> None:
        dofs = np.ascontiguousarray(dofs, dtype=np.int64)
        E, k = dofs.shape
        rows = np.repeat(dofs, k, axis=1).ravel()
        cols = np.tile(dofs, (1, k)).ravel()
        key, inv = np.unique(rows * ndof + cols, return_inverse=True)
        if key.size >= 2 ** 31:
            raise ValueError(f"element pattern: {key.size} non-zeros exceed the int32 index range")
        self.ndof, self.nnz, self.dofs = int(ndof), int(key.size), dofs
        self.scatter = np.ascontiguousarray(inv.reshape(E, k, k), dtype=np.int32)
        self.indices = (key % ndof).astype(np.int32)
        self.indptr = np.searchsorted(key // ndof, np.arange(ndof + 1)).astype(np.int32)

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        """The matrix of pattern data ``data`` (nnz,) (own index arrays: in-place scipy operations on one result
        cannot corrupt another)."""
        A = sp.csr_matrix((data, self.indices.copy(), self.indptr.copy()), shape=(self.ndof, self.ndof), copy=False)
        A.has_sorted_indices = True
        return A

    def assemble(self, blocks: np.ndarray) -> np.ndarray:
        """Pattern data (nnz,) of Σ_e blocks[e] (E, k, k) placed at the element DOFs."""
        return np.bincount(self.scatter.ravel(), weights=np.ascontiguousarray(blocks, dtype=float).ravel(),
                           minlength=self.nnz)

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Data positions (n,) of entries (rows[i], cols[i]), −1 where the pattern has no such entry."""
        key = np.asarray(rows, np.int64) * self.ndof + np.asarray(cols, np.int64)
        keys = np.repeat(np.arange(self.ndof, dtype=np.int64), np.diff(self.indptr)) * self.ndof + self.indices
        j = np.minimum(np.searchsorted(keys, key), keys.size - 1)     # keys ascend: rows, then sorted columns
        return np.where(keys[j] == key, j, -1)

    def data_of(self, A: sp.spmatrix, name: str = "matrix") -> np.ndarray:
        """Pattern data (nnz,) of the sparse matrix A, whose non-zeros must lie in the pattern."""
        A = sp.coo_matrix(A)
        pos = self.positions(A.row, A.col)
        if np.any(pos < 0):
            i = int(np.flatnonzero(pos < 0)[0])
            raise ValueError(f"{name}: entry ({A.row[i]}, {A.col[i]}) lies outside the element pattern")
        return np.bincount(pos, weights=A.data, minlength=self.nnz)

    def submatrix(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(indptr, indices, src) of the CSR submatrix A[rows][:, cols] (rows, cols sorted index arrays): its data
        is ``data[src]`` for any pattern data ``data``."""
        col_new = np.full(self.ndof, -1, np.int64)
        col_new[np.asarray(cols)] = np.arange(len(cols))
        src, ind, ptr = [], [], [0]
        for r in np.asarray(rows):
            lo, hi = self.indptr[r], self.indptr[r + 1]
            c = col_new[self.indices[lo:hi]]
            keep = c >= 0
            src.append(np.arange(lo, hi)[keep])
            ind.append(c[keep])
            ptr.append(ptr[-1] + int(keep.sum()))
        return (np.asarray(ptr, np.int32), np.concatenate(ind).astype(np.int32) if ind else np.zeros(0, np.int32),
                np.concatenate(src).astype(np.int64) if src else np.zeros(0, np.int64))
