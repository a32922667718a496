"""LaTeX printing of the scalar CasADi expressions the Lyapunov terms are built from
(``auvswarm lyapunov TERM --latex``): symbol names to LaTeX, operations to LaTeX.
"""
from __future__ import annotations

import casadi as ca

_LATEX_NAMES = {
    "mu": r"\mu", "M": r"M", "pi": r"\pi", "N": r"N", "s": r"s", "phi": r"\phi",
    "phit": r"\phi_{\tau}", "rt": r"\tilde\rho", "Dt": r"\tilde D", "dtau": r"\Delta\tau",
    "Delta": r"\Delta", "e_theta": r"e_{\theta}", "e_psi": r"e_{\psi}", "e_q": r"e_{q}",
    "e_r": r"e_{r}", "theta": r"\theta", "e": r"e", "Mp": r"M_{p}",
    "rho_d": r"\rho_{d}", "rho_d_dot": r"\dot\rho_{d}", "rho_bar": r"\bar\rho",
    "tau_bar": r"\bar\tau", "theta_c": r"\theta_{c}", "psi_c": r"\psi_{c}",
    "theta_c_dot": r"\dot\theta_{c}", "psi_c_dot": r"\dot\psi_{c}", "U": "U",
    "Delta_z": r"\Delta_{z}", "Delta_i": r"\Delta_{i}",
}

_BIN = {ca.OP_ADD: "+", ca.OP_SUB: "-"}
_FUN = {ca.OP_SIN: r"\sin", ca.OP_COS: r"\cos", ca.OP_TAN: r"\tan", ca.OP_TANH: r"\tanh",
        ca.OP_EXP: r"\exp", ca.OP_LOG: r"\log", ca.OP_ATAN: r"\arctan", ca.OP_ASIN: r"\arcsin"}
#: Unary operations printed as their argument between two delimiters.
_WRAP = {ca.OP_FLOOR: (r"\left\lfloor ", r" \right\rfloor"), ca.OP_SQRT: (r"\sqrt{", "}"),
         ca.OP_FABS: (r"\left|", r"\right|"),
         ca.OP_SIGN: (r"\operatorname{sign}\left(", r"\right)")}


def _latex_name(name: str) -> str:
    """LaTeX of a symbol name; ``base_k`` (an entry of a vector symbol) as base_{k+1}."""
    base, _, idx = name.partition("_")
    if name in _LATEX_NAMES:
        return _LATEX_NAMES[name]
    if base in _LATEX_NAMES and idx.isdigit():
        return f"{_LATEX_NAMES[base]}_{{{int(idx) + 1}}}"
    return name.replace("_", r"\_")


def to_latex(e: ca.SX) -> str:
    """LaTeX of a scalar SX expression (the operations the terms use)."""
    if e.numel() != 1:
        return r"\begin{bmatrix}" + r" \\ ".join(to_latex(e[k]) for k in range(e.numel())) \
            + r"\end{bmatrix}"
    if e.is_symbolic():
        return _latex_name(e.name())
    if e.is_constant():
        v = float(ca.DM(e))
        return f"{v:.6g}"
    op = e.op()
    a = e.dep(0)
    if op in _BIN:
        b = to_latex(e.dep(1))
        if op == ca.OP_SUB and e.dep(1).op() in (ca.OP_ADD, ca.OP_SUB):
            b = rf"\left({b}\right)"
        return f"{to_latex(a)} {_BIN[op]} {b}"
    if op == ca.OP_MUL:
        return " ".join(_factor(x) for x in (a, e.dep(1)))
    if op == ca.OP_DIV:
        return rf"\frac{{{to_latex(a)}}}{{{to_latex(e.dep(1))}}}"
    if op == ca.OP_NEG:
        return f"-{_factor(a)}"
    if op == ca.OP_SQ:
        return f"{_factor(a, power=True)}^{{2}}"
    if op == ca.OP_TWICE:
        return f"2 {_factor(a)}"
    if op in _WRAP:
        left, right = _WRAP[op]
        return f"{left}{to_latex(a)}{right}"
    if op in (ca.OP_FMIN, ca.OP_FMAX):
        f = r"\min" if op == ca.OP_FMIN else r"\max"
        return rf"{f}\left({to_latex(a)}, {to_latex(e.dep(1))}\right)"
    if op in _FUN:
        return rf"{_FUN[op]}\left({to_latex(a)}\right)"
    return rf"\operatorname{{op{op}}}\left({to_latex(a)}\right)"


def _factor(x: ca.SX, power: bool = False) -> str:
    """LaTeX of ``x`` as a factor of a product (or base of a power): parenthesized
    where it is a sum, a negation or a negative constant."""
    s = to_latex(x)
    if (not x.is_symbolic() and not x.is_constant()
            and x.op() in (ca.OP_ADD, ca.OP_SUB, ca.OP_NEG) or (power and x.op() == ca.OP_MUL)):
        return rf"\left({s}\right)"
    if x.is_constant() and float(ca.DM(x)) < 0:
        return rf"\left({s}\right)"
    return s
