"""``propagate(T, method="layers")``: the paper's layer-by-layer recursion (Eq. 14).

It lives with the layers it walks: the weights stage comes before the layering
and never imports it (``tools/imports.py``), so this stage adds the method to
:func:`granet.propagate` (``granet.weights._propagate.SOLVERS``) when it is
imported, which ``import granet`` always does.
"""

import warnings

import numpy as np
import scipy.sparse as sp

from .._errors import GranetWarning, InputError
from ..network import Neighbours
from ._layers import layers


def by_layers(T, b, layering=None):
    """Block forward substitution over layers: Eq. (14) with intra-layer solves.

    ``layering`` defaults to :func:`granet.layers` on the undirected transmission graph.
    """
    from scipy.sparse.linalg import spsolve

    if layering is None:
        C = Neighbours(T.n_grains, np.column_stack([T.senders, T.supporters]), packing=T.packing)
        with warnings.catch_warnings():  # a degenerate layering does not affect the solve
            warnings.simplefilter("ignore", GranetWarning)
            layering = layers(C, T)
    lay = np.asarray(layering.layer)
    if lay.shape != (T.n_grains,):
        raise InputError("the layering belongs to another packing")
    if T.n_grains == 0:
        return np.zeros(0)
    Q = T.matrix
    Qt = Q.T.tocsr()  # row i: the weight i receives
    w = np.zeros(T.n_grains)
    inflow = np.zeros(T.n_grains)
    key = np.where(lay < 0, lay.max() + 1, lay)  # unreached grains form the last block
    order = np.argsort(key)  # the order inside a block does not matter
    bounds = np.searchsorted(key[order], np.arange(int(key.max()) + 2))
    for a, z in zip(bounds[:-1], bounds[1:]):
        idx = order[a:z]
        rhs = b[idx] + inflow[idx]
        inner = Qt[idx][:, idx]
        if inner.nnz:
            w[idx] = spsolve((sp.identity(idx.size) - inner).tocsc(), rhs)
        else:
            w[idx] = rhs
        # this block's transmissions, to later blocks (and to its own grains, solved already:
        # that inflow is never read)
        out = Q[idx].tocoo()
        np.add.at(inflow, out.col, out.data * w[idx[out.row]])
    return w
