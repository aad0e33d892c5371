"""Four sums at once as one vector: the reduced model's predictor (numba intrinsics).

    a0, a1, a2, a3 = lane_sum(init, 0, cx, cy, u, v, base, lo, hi)

computes, for q = 0..3,

    init[4 k + q] + sum_{m = lo}^{hi - 1} (cx[base + 4 m + q] u[m] - cy[base + 4 m + q] v[m])

left to right in m, in one ``<4 x double>`` accumulator: each lane does exactly
the operations, in exactly the order, of the scalar loop ``a += cx * u - cy * v``
(IEEE multiply, subtract, add; no fused multiply-add, no reassociation: fastmath
stays off), so the result is bitwise that of the scalar code, four times fewer
instructions. ``lane_sum1`` is the same without the second term
(``init + sum cx u``). ``lane_block_into`` is a product matrix x vector, BLOCK_LANES vectors
of four rows at once (see there); ``lane_dot12`` twelve sums of six terms (the crack's resultants and
pseudo-force). numba's loop vectoriser cannot do this by itself: each
lane is a reduction, which it may only vectorise with reassociation.

Arguments: ``init``, ``cx``, ``cy`` contiguous float64 arrays holding the
coefficients lane by lane (``[..., term, lane]`` flattened), ``k`` the index of
the four initial values in ``init``, ``u``, ``v`` float64 arrays indexed by the
term, ``base`` the flat offset of term 0, ``lo``/``hi`` the term range
(unsigned). Nothing is bounds-checked: the caller (``_reduced_kernels.predict_reduced``) owns
the layout (``newmark._prediction_groups``).
"""
from __future__ import annotations

import llvmlite.ir as ir
from numba import types
from numba.extending import intrinsic

__all__ = ["lane_sum", "lane_sum1", "lane_block_into", "BLOCK_LANES", "lane_dot12"]

_F64 = ir.DoubleType()
_V4 = ir.VectorType(_F64, 4)
_I64 = ir.IntType(64)
_I32 = ir.IntType(32)


def _data(context, builder, aty, val):
    return context.make_array(aty)(context, builder, val).data


def _as_i64(builder, v):
    return builder.zext(v, _I64) if v.type.width < 64 else v


def _splat(builder, x):
    undef = ir.Constant(_V4, ir.Undefined)
    one = builder.insert_element(undef, x, ir.Constant(_I32, 0))
    return builder.shuffle_vector(one, undef, ir.Constant(ir.VectorType(_I32, 4), [0, 0, 0, 0]))


def _load4(builder, ptr, off):
    return builder.load(builder.bitcast(builder.gep(ptr, [off]), _V4.as_pointer()), align=8)


def _build(context, builder, sig, args, two: bool):
    if two:
        init_a, k_v, cx_a, cy_a, u_a, v_a, base_v, lo_v, hi_v = args
        aty = sig.args
        pinit, pcx, pcy, pu, pv = (_data(context, builder, aty[i], args[i]) for i in (0, 2, 3, 4, 5))
    else:
        init_a, k_v, cx_a, u_a, base_v, lo_v, hi_v = args
        aty = sig.args
        pinit, pcx, pu = (_data(context, builder, aty[i], args[i]) for i in (0, 2, 3))
    k = _as_i64(builder, k_v)
    base = _as_i64(builder, base_v)
    lo = _as_i64(builder, lo_v)
    hi = _as_i64(builder, hi_v)
    start = _load4(builder, pinit, builder.mul(k, ir.Constant(_I64, 4)))
    pre = builder.block
    head = builder.append_basic_block("lanes_head")
    body = builder.append_basic_block("lanes_body")
    done = builder.append_basic_block("lanes_done")
    builder.branch(head)
    builder.position_at_end(head)
    m = builder.phi(_I64)
    acc = builder.phi(_V4)
    m.add_incoming(lo, pre)
    acc.add_incoming(start, pre)
    builder.cbranch(builder.icmp_unsigned("<", m, hi), body, done)
    builder.position_at_end(body)
    off = builder.add(base, builder.mul(m, ir.Constant(_I64, 4)))
    t = builder.fmul(_load4(builder, pcx, off), _splat(builder, builder.load(builder.gep(pu, [m]))))
    if two:
        t = builder.fsub(t, builder.fmul(_load4(builder, pcy, off), _splat(builder, builder.load(builder.gep(pv, [m])))))
    nacc = builder.fadd(acc, t)
    m.add_incoming(builder.add(m, ir.Constant(_I64, 1)), body)
    acc.add_incoming(nacc, body)
    builder.branch(head)
    builder.position_at_end(done)
    vals = [builder.extract_element(acc, ir.Constant(_I32, q)) for q in range(4)]
    return context.make_tuple(builder, sig.return_type, vals)


@intrinsic
def lane_sum(typingctx, init, k, cx, cy, u, v, base, lo, hi):
    """(init[4k+q] + sum_m cx[base+4m+q] u[m] - cy[base+4m+q] v[m]) for q = 0..3 (module docstring)."""
    sig = types.UniTuple(types.float64, 4)(init, k, cx, cy, u, v, base, lo, hi)
    return sig, lambda context, builder, s, args: _build(context, builder, s, args, True)


@intrinsic
def lane_sum1(typingctx, init, k, cx, u, base, lo, hi):
    """(init[4k+q] + sum_m cx[base+4m+q] u[m]) for q = 0..3 (module docstring)."""
    sig = types.UniTuple(types.float64, 4)(init, k, cx, u, base, lo, hi)
    return sig, lambda context, builder, s, args: _build(context, builder, s, args, False)


#: vectors of four rows that lane_block_into keeps in registers at once
BLOCK_LANES = 6


def _build_block(context, builder, sig, args):
    out_a, k_v, cx_a, u_a, n_v = args
    aty = sig.args
    pout, pcx, pu = (_data(context, builder, aty[i], args[i]) for i in (0, 2, 3))
    k = _as_i64(builder, k_v)
    n = _as_i64(builder, n_v)
    w = 4 * BLOCK_LANES
    base = builder.mul(builder.mul(k, n), ir.Constant(_I64, w))
    zero = ir.Constant(_V4, [0.0] * 4)
    pre = builder.block
    head = builder.append_basic_block("block_head")
    body = builder.append_basic_block("block_body")
    term = builder.append_basic_block("block_term")
    latch = builder.append_basic_block("block_latch")
    done = builder.append_basic_block("block_done")
    builder.branch(head)
    builder.position_at_end(head)
    m = builder.phi(_I64)
    m.add_incoming(ir.Constant(_I64, 0), pre)
    accs = []
    for _ in range(BLOCK_LANES):
        a = builder.phi(_V4)
        a.add_incoming(zero, pre)
        accs.append(a)
    builder.cbranch(builder.icmp_unsigned("<", m, n), body, done)
    builder.position_at_end(body)
    um = builder.load(builder.gep(pu, [m]))
    builder.cbranch(builder.fcmp_unordered("!=", um, ir.Constant(_F64, 0.0)), term, latch)
    builder.position_at_end(term)
    us = _splat(builder, um)
    off = builder.add(base, builder.mul(m, ir.Constant(_I64, w)))
    new = [builder.fadd(a, builder.fmul(_load4(builder, pcx, builder.add(off, ir.Constant(_I64, 4 * j))), us))
           for j, a in enumerate(accs)]
    builder.branch(latch)
    builder.position_at_end(latch)
    for a, b in zip(accs, new):
        p = builder.phi(_V4)
        p.add_incoming(a, body)
        p.add_incoming(b, term)
        a.add_incoming(p, latch)
    m.add_incoming(builder.add(m, ir.Constant(_I64, 1)), latch)
    builder.branch(head)
    builder.position_at_end(done)
    for j, a in enumerate(accs):
        dst = builder.gep(pout, [builder.add(builder.mul(k, ir.Constant(_I64, w)), ir.Constant(_I64, 4 * j))])
        builder.store(a, builder.bitcast(dst, _V4.as_pointer()), align=8)
    return context.get_dummy_value()


@intrinsic
def lane_block_into(typingctx, out, k, cx, u, n):
    """out[w k + r] = sum over m < n with u[m] != 0 of cx[w (k n + m) + r] u[m], r < w = 4 BLOCK_LANES,
    each a sum from +0 in the order of m: rows w k .. w k + w - 1 of the product of a matrix
    (columns m, stored w rows by w rows: ``cx`` = [block k, column m, row r] flattened) by ``u``, kept
    as BLOCK_LANES vectors in registers and stored as vectors at the end. A term with u[m] = 0 would
    add a signed zero, which leaves such a sum unchanged, so skipping it is bitwise the same."""
    sig = types.none(out, k, cx, u, n)
    return sig, _build_block


def _build_dot12(context, builder, sig, args):
    pcx = _data(context, builder, sig.args[0], args[0])
    accs = None
    for j, u in enumerate(args[1:]):
        us = _splat(builder, u)
        terms = [builder.fmul(_load4(builder, pcx, ir.Constant(_I64, 12 * j + 4 * a)), us) for a in range(3)]
        accs = terms if accs is None else [builder.fadd(x, t) for x, t in zip(accs, terms)]
    vals = [builder.extract_element(a, ir.Constant(_I32, q)) for a in accs for q in range(4)]
    return context.make_tuple(builder, sig.return_type, vals)


@intrinsic
def lane_dot12(typingctx, cx, u0, u1, u2, u3, u4, u5):
    """The twelve sums cx[r] u0 + cx[12 + r] u1 + ... + cx[60 + r] u5, r < 12, left to right (the first
    product starts each sum, as in the written-out expression), as three vectors of four; ``cx`` is
    [term, row] flattened (72 values)."""
    sig = types.UniTuple(types.float64, 12)(cx, u0, u1, u2, u3, u4, u5)
    return sig, _build_dot12
