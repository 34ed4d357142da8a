"""The vbr codec's chunk streams: grid indices -> prediction residuals -> Rice codes.

Within a chunk every animated track picks a prediction order o in {0, 1, 2} (none, the
previous sample, linear extrapolation from the two previous): the residual is the o-th
difference of the indices. Its first o values ("heads": the first sample, then its first
difference...) are written with a per-component bit width, the rest are zigzagged and
Rice-coded with the per-component parameter that codes them in the fewest bits. Decoding
is o cumulative sums, done for all tracks of an order at once.

Layout of a chunk (stream version 2), all tracks at once in each field: the chunk's grid
offset of each track (4 bits: its step is the clip step times 2^(offset / 8)), orders (2
bits), the first component's Rice k (5 bits), the other two as zigzagged steps from the
one before (unary: the three are usually alike), the head width (6 bits) of each
component, the heads, then the Rice codes. Version 1 stored every k in 5 bits.
"""

from __future__ import annotations

import numpy as np

from ..errors import CodecError
from .bitstream import BitReader, BitWriter, bit_width, rice_cost, unzigzag, zigzag

try:
    from .._vbr_speedups import chunk_bits as _c_chunk_bits, write_chunks as _c_write_chunks
except ImportError:  # not built: the numpy path
    _c_chunk_bits = _c_write_chunks = None

ORDERS = (0, 1, 2)
_ORDER_BITS, _K_BITS, _WIDTH_BITS, OFFSET_BITS = 2, 5, 6, 4
MAX_K = (1 << _K_BITS) - 1
MAX_OFFSET = (1 << OFFSET_BITS) - 1
_WINDOW = 3                   # Rice parameters tried around the mean's (see _rice_bits)


def _differences(n: np.ndarray, order: int) -> np.ndarray:
    e = n
    for _ in range(order):
        e = np.concatenate([e[:1], np.diff(e, axis=0)])
    return e


class Plan:
    """How one track's indices in one chunk are coded, and what that costs in bits."""

    __slots__ = ("order", "ks", "widths", "heads", "rest", "bits")

    def __init__(self, order, ks, widths, heads, rest, bits):
        self.order, self.ks, self.widths, self.heads, self.rest, self.bits = order, ks, widths, heads, rest, bits


def plan(n: np.ndarray) -> Plan:
    """The cheapest order for indices n [L, 3]."""
    best = None
    for order in ORDERS:
        if order and order >= len(n):
            break
        e = _differences(n, order)
        heads, rest = zigzag(e[:order]), zigzag(e[order:])
        widths = np.array([bit_width(heads[:, c]) for c in range(3)], np.int64)
        ks, bits = np.zeros(3, np.int64), _ORDER_BITS + _K_BITS + 3 * _WIDTH_BITS + order * int(widths.sum())
        for c in range(3):
            ks[c], cost = rice_cost(rest[:, c], MAX_K)
            bits += cost
        bits += int(_k_step_bits(ks))
        if best is None or bits < best.bits:
            best = Plan(order, ks, widths, heads, rest, bits)
    return best


def _k_step_bits(ks: np.ndarray) -> np.ndarray:
    """Bits of the second and third components' Rice parameters, coded as the zigzagged
    step from the one before in unary: [..., 3] -> [...]."""
    return (zigzag(np.diff(ks, axis=-1)).astype(np.int64) + 1).sum(axis=-1)


def chunk_bits(n: np.ndarray, chunks: list[tuple[int, int]], accelerated: bool = True) -> np.ndarray:
    """``plan(n[a:b]).bits`` of every chunk [C], computed for all chunks at once (the
    search's cost of a track on a grid): in C when the accelerator is built, else numpy."""
    if accelerated and _c_chunk_bits is not None and chunks:
        bounds = np.array(chunks, np.int64)
        out = _c_chunk_bits(np.ascontiguousarray(n, np.int64), bounds[:, 0].copy(),
                            (bounds[:, 1] - bounds[:, 0]).copy())
        return np.frombuffer(out, np.int64)
    return _batch(n, chunks)[0].min(axis=0)


def chunk_plans(n: np.ndarray, chunks: list[tuple[int, int]]) -> list[Plan]:
    """``plan(n[a:b])`` of every chunk, from the same batch."""
    bits, ks, widths, z, heads = _batch(n, chunks)
    out = []
    for c, order in enumerate(bits.argmin(axis=0)):                  # the first cheapest, as plan
        length = chunks[c][1] - chunks[c][0]
        h = heads[order][c, :, :order].T if order else np.zeros((0, 3), np.uint64)
        out.append(Plan(int(order), ks[order, c], widths[order, c], h, z[order, c, :, order:length].T,
                        int(bits[order, c])))
    return out


def _batch(n: np.ndarray, chunks: list[tuple[int, int]]):
    """Every order's bits [order, C], Rice k [order, C, 3], head widths [order, C, 3],
    zigzagged residuals past the heads [order, C, 3, L] and heads (per order, [C, 3, order])
    of all chunks: side by side, a short last one padded (the padding zeroed before
    counting), samples on the last axis (numpy reduces it fastest)."""
    starts = np.array([a for a, _ in chunks], np.int64)
    lengths = np.array([b - a for a, b in chunks], np.int64)
    width = int(lengths.max())
    rows = starts[:, None] + np.minimum(np.arange(width), lengths[:, None] - 1)
    e0 = n[rows].transpose(0, 2, 1)                                    # [C, 3, L]
    e1 = np.concatenate([e0[..., :1], np.diff(e0, axis=-1)], axis=-1)
    e2 = np.concatenate([e1[..., :1], np.diff(e1, axis=-1)], axis=-1)
    z = zigzag(np.stack([e0, e1, e2]))                                 # [order, C, 3, L]
    heads = [None, z[1, ..., :1].copy(), z[2, ..., :2].copy()]
    widths = np.zeros(z.shape[:3], np.int64)                           # head width per component
    widths[1] = _bit_lengths(heads[1].max(axis=-1))
    widths[2] = _bit_lengths(heads[2].max(axis=-1))
    z[1, ..., :1] = 0                                                  # heads are not Rice-coded
    z[2, ..., :2] = 0
    if lengths.min() < width:
        z = np.where((np.arange(width)[None] < lengths[:, None])[None, :, None, :], z, np.uint64(0))
    orders = np.arange(3)[:, None]
    counts = lengths[None] - orders                                    # [order, C]
    rice, ks = _rice_bits(z, np.maximum(counts, 1))
    bits = (_ORDER_BITS + _K_BITS + 3 * _WIDTH_BITS + orders * widths.sum(axis=2) + rice.sum(axis=2)
            + _k_step_bits(ks))
    bits = np.where((orders > 0) & (counts <= 0), np.iinfo(np.int64).max, bits)
    return bits, ks, widths, z, heads


def _bit_lengths(z: np.ndarray) -> np.ndarray:
    """int.bit_length of each non-negative value (exact below 2^53: frexp's exponent)."""
    return np.frexp(z.astype(np.float64))[1].astype(np.int64)


def _rice_bits(z: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Fewest Rice bits of each series z [..., L] of ``counts`` [...] values (zeros past
    them) and the k that gives them (the first such, as ``rice_cost``): [...] each, k in
    0..MAX_K.

    The cost n (k + 1) + sum(z >> k) is convex in k, so it is evaluated on a window of
    _WINDOW k around log2 of the mean; a minimum on the window's edge (not the range's) is
    not proven and falls back to every k."""
    counts = counts.reshape(counts.shape + (1,) * (z.ndim - 1 - counts.ndim))
    mean = z.sum(axis=-1, dtype=np.float64) / counts
    lo = np.clip(np.floor(np.log2(mean + 1.0)).astype(np.int64) - _WINDOW // 2, 0, MAX_K + 1 - _WINDOW)
    ks = lo[None] + np.arange(_WINDOW).reshape((_WINDOW,) + (1,) * lo.ndim)       # [W, ...]
    cost = _rice_costs(z, ks, counts)
    at = cost.argmin(axis=0)
    k = np.take_along_axis(ks, at[None], 0)[0]
    unproven = ((at == 0) & (k > 0)) | ((at == _WINDOW - 1) & (k < MAX_K))
    best = cost.min(axis=0)
    if unproven.any():                            # every k, for those series alone
        zu = z[unproven]
        cu = np.broadcast_to(counts, lo.shape)[unproven]
        every = np.broadcast_to(np.arange(MAX_K + 1)[:, None], (MAX_K + 1, zu.shape[0]))
        full = _rice_costs(zu, every, cu)
        best[unproven], k[unproven] = full.min(axis=0), full.argmin(axis=0)
    return best, k


def _rice_costs(z: np.ndarray, ks: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Rice bits of z [..., L] for parameters ks [K, ...] -> [K, ...]."""
    shifted = (z[None] >> ks[..., None].astype(np.uint64)).sum(axis=-1).astype(np.int64)
    return counts * (ks + 1) + shifted


def write_chunks(indices: list[np.ndarray], offsets: np.ndarray, chunks: list[tuple[int, int]],
                 version: int = 2, accelerated: bool = True) -> list[bytes]:
    """Every chunk's bytes from the animated tracks' grid indices ([F, 3] each) and the
    chunks' grid offsets [C, tracks]: each track coded by its cheapest plan. In C when the
    accelerator is built (the same bytes)."""
    if accelerated and _c_write_chunks is not None and chunks:
        bounds = np.array(chunks, np.int64)
        return _c_write_chunks([np.ascontiguousarray(n, np.int64) for n in indices], bounds[:, 0].copy(),
                               (bounds[:, 1] - bounds[:, 0]).copy(),
                               np.ascontiguousarray(offsets, np.int64).reshape(len(chunks), len(indices)), version)
    plans = [chunk_plans(n, chunks) for n in indices]            # [track][chunk]
    return [write_chunk([p[c] for p in plans], offsets[c], version) for c in range(len(chunks))]


def write_chunk(plans: list[Plan], offsets, version: int = 2) -> bytes:
    """A chunk in the layout of stream ``version`` (the current one, or 1 to test readers)."""
    w = BitWriter()
    if not plans:
        return w.getvalue()
    w.fixed(offsets, OFFSET_BITS)
    w.fixed([p.order for p in plans], _ORDER_BITS)
    ks = np.array([p.ks for p in plans], np.int64)                     # [tracks, 3]
    if version == 1:
        w.fixed(ks.ravel(), _K_BITS)
    else:
        w.fixed(ks[:, 0], _K_BITS)
        w.rice(zigzag(np.diff(ks, axis=1).ravel()), 0)
    w.fixed(np.concatenate([p.widths for p in plans]), _WIDTH_BITS)
    heads = [p.heads.T.ravel() for p in plans]                          # component-major
    head_w = [np.repeat(p.widths, p.order) for p in plans]
    w.fixed(np.concatenate(heads), np.concatenate(head_w))
    rest = [p.rest.T.ravel() for p in plans]
    rest_k = [np.repeat(p.ks, p.rest.shape[0]) for p in plans]
    w.rice(np.concatenate(rest), np.concatenate(rest_k))
    return w.getvalue()


def read_chunk(data: bytes, n_tracks: int, length: int, version: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Grid offsets [n_tracks] and grid indices [n_tracks, length, 3] of a chunk's animated
    tracks (stream version 1: the three Rice parameters in 5 bits each)."""
    out = np.zeros((n_tracks, length, 3), np.int64)
    if n_tracks == 0 or length == 0:
        return np.zeros(n_tracks, np.int64), out
    r = BitReader(data)
    offsets = r.fixed(n_tracks, OFFSET_BITS).astype(np.int64)
    orders = r.fixed(n_tracks, _ORDER_BITS).astype(np.int64)
    if orders.max() > ORDERS[-1] or np.any((orders > 0) & (orders >= length)):
        raise CodecError("bad prediction order in a chunk")
    ks = _read_ks(r, n_tracks, version)
    widths = r.fixed(3 * n_tracks, _WIDTH_BITS).astype(np.int64).reshape(n_tracks, 3)
    heads = unzigzag(r.fixed(int(3 * orders.sum()),
                             np.concatenate([np.repeat(widths[t], orders[t]) for t in range(n_tracks)])))
    rest_len = length - orders
    rest_k = np.concatenate([np.repeat(ks[t], rest_len[t]) for t in range(n_tracks)])
    rest = unzigzag(r.rice(rest_k.size, rest_k))
    _scatter(out, orders, heads, rest, length)
    for order in ORDERS[1:]:
        sel = orders == order
        if sel.any():
            e = out[sel]
            for _ in range(order):
                e = np.cumsum(e, axis=1)
            out[sel] = e
    return offsets, out


def _read_ks(r: BitReader, n_tracks: int, version: int) -> np.ndarray:
    if version == 1:
        return r.fixed(3 * n_tracks, _K_BITS).astype(np.int64).reshape(n_tracks, 3)
    first = r.fixed(n_tracks, _K_BITS).astype(np.int64)
    steps = unzigzag(r.rice(2 * n_tracks, 0)).reshape(n_tracks, 2)
    ks = np.cumsum(np.concatenate([first[:, None], steps], axis=1), axis=1)
    if ks.min() < 0 or ks.max() > MAX_K:
        raise CodecError("bad Rice parameter in a chunk")
    return ks


def _scatter(out: np.ndarray, orders: np.ndarray, heads: np.ndarray, rest: np.ndarray, length: int):
    """Put heads and Rice values back as each track's residual series (component-major)."""
    h_at = r_at = 0
    for t, o in enumerate(orders):
        nh, nr = 3 * o, 3 * (length - o)
        out[t, :o] = heads[h_at:h_at + nh].reshape(3, o).T
        out[t, o:] = rest[r_at:r_at + nr].reshape(3, length - o).T
        h_at += nh
        r_at += nr
