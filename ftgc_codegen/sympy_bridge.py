"""Translate CasADi SX expressions into SymPy, for the symbolic half of the exactness check (SPEC §2).

Walks the instruction list of an SXFunction. Expressions that call external functions (interpolants, lookup
tables) or use operations without a SymPy counterpart raise NotSymbolic: the check then reports "numeric only".
"""

from __future__ import annotations

import casadi as ca
import sympy as sp


class NotSymbolic(Exception):
    """The expression cannot be represented in SymPy."""


def _ops() -> dict[int, object]:
    u = {
        ca.OP_NEG: lambda a: -a,
        ca.OP_SQ: lambda a: a**2,
        ca.OP_SQRT: sp.sqrt,
        ca.OP_SIN: sp.sin,
        ca.OP_COS: sp.cos,
        ca.OP_TAN: sp.tan,
        ca.OP_ASIN: sp.asin,
        ca.OP_ACOS: sp.acos,
        ca.OP_ATAN: sp.atan,
        ca.OP_EXP: sp.exp,
        ca.OP_LOG: sp.log,
        ca.OP_FABS: sp.Abs,
        ca.OP_INV: lambda a: 1 / a,
        ca.OP_SINH: sp.sinh,
        ca.OP_COSH: sp.cosh,
        ca.OP_TANH: sp.tanh,
        ca.OP_SIGN: sp.sign,
        ca.OP_TWICE: lambda a: 2 * a,
        ca.OP_ASSIGN: lambda a: a,
        ca.OP_NOT: lambda a: sp.Piecewise((1, sp.Eq(a, 0)), (0, True)),
    }
    b = {
        ca.OP_ADD: lambda a, c: a + c,
        ca.OP_SUB: lambda a, c: a - c,
        ca.OP_MUL: lambda a, c: a * c,
        ca.OP_DIV: lambda a, c: a / c,
        ca.OP_POW: lambda a, c: a**c,
        ca.OP_CONSTPOW: lambda a, c: a**c,
        ca.OP_ATAN2: sp.atan2,
        ca.OP_FMIN: sp.Min,
        ca.OP_FMAX: sp.Max,
        ca.OP_LT: lambda a, c: sp.Piecewise((1, sp.StrictLessThan(a, c)), (0, True)),
        ca.OP_LE: lambda a, c: sp.Piecewise((1, sp.LessThan(a, c)), (0, True)),
        ca.OP_EQ: lambda a, c: sp.Piecewise((1, sp.Eq(a, c)), (0, True)),
        ca.OP_NE: lambda a, c: sp.Piecewise((1, sp.Ne(a, c)), (0, True)),
        ca.OP_IF_ELSE_ZERO: lambda cond, a: sp.Piecewise((a, sp.Ne(cond, 0)), (0, True)),
        ca.OP_COPYSIGN: lambda a, c: sp.Abs(a) * sp.sign(c),
    }
    return {"unary": u, "binary": b}


_OPS = _ops()


def to_sympy(expr: ca.SX, symbols: list[ca.SX], max_instructions: int = 3000) -> tuple[list[sp.Expr], list[sp.Symbol]]:
    """Return (entries of expr as SymPy, the SymPy symbols standing for ``symbols``), expr read column-major."""
    ins = [ca.vertcat(*symbols)] if symbols else []
    fn = ca.Function("to_sympy", ins, [ca.vec(ca.densify(expr))])
    names = [str(s) for s in symbols]
    syms = [sp.Symbol(n, real=True) for n in names]
    n_instr = fn.n_instructions()
    if n_instr > max_instructions:
        raise NotSymbolic(f"expression has {n_instr} operations (limit {max_instructions})")
    unary, binary = _OPS["unary"], _OPS["binary"]
    # an operation SymPy cannot take is found before any expression is built (building one can take minutes)
    known = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, *unary, *binary}
    for k in range(n_instr):
        if fn.instruction_id(k) not in known:
            raise NotSymbolic(f"operation {fn.instruction_id(k)} has no SymPy counterpart")
    work: dict[int, sp.Expr] = {}
    out: list[sp.Expr] = [sp.Integer(0)] * expr.numel()
    for k in range(n_instr):
        op = fn.instruction_id(k)
        i_in = fn.instruction_input(k)
        i_out = fn.instruction_output(k)
        if op == ca.OP_INPUT:
            work[i_out[0]] = syms[i_in[1]]
        elif op == ca.OP_OUTPUT:
            out[i_out[1]] = work[i_in[0]]
        elif op == ca.OP_CONST:
            work[i_out[0]] = sp.nsimplify(fn.instruction_constant(k), rational=True)
        elif op in unary:
            work[i_out[0]] = unary[op](work[i_in[0]])
        elif op in binary:
            work[i_out[0]] = binary[op](work[i_in[0]], work[i_in[1]])
        else:
            raise NotSymbolic(f"operation {op} has no SymPy counterpart")
    return out, syms


def is_zero(exprs: list[sp.Expr], timeout_ops: int = 4000) -> bool | None:
    """True if every entry simplifies to 0, False if one provably does not, None if SymPy cannot decide."""
    for e in exprs:
        if sp.count_ops(e) > timeout_ops:
            return None
        s = sp.simplify(sp.cancel(sp.together(e)))
        if s == 0:
            continue
        s = sp.simplify(sp.expand_trig(s))
        if s != 0:
            return False if _nonzero_somewhere(s) else None
    return True


def _nonzero_somewhere(e: sp.Expr, tries: int = 5) -> bool:
    """Evaluate at random points to 50 digits: a clearly non-zero value refutes identity with zero."""
    import random

    rnd = random.Random(0)
    syms = sorted(e.free_symbols, key=str)
    for _ in range(tries):
        pt = {s: sp.Rational(rnd.randint(-900, 900), 1000) for s in syms}
        try:
            v = complex(sp.N(e.subs(pt), 50))
        except (TypeError, ValueError, ZeroDivisionError):
            continue
        if abs(v) > 1e-30:
            return True
    return False
