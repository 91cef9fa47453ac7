"""Inline small helpers into a function's source: the eccentric env's float path without its Python calls.

:func:`lorentz_gym.eccentric.advance_eccentric` is written once for every numerics namespace ``xp`` and
gets its RK4 stage sines and cosines from ``xp.sincos_pair`` (15 calls per control step). On Python
floats a Python call costs about as much as five float operations, and those calls were a sixth of
the single env's reference step. :func:`inline_call` builds, from the function's own source, the same
function with the calls of the helpers replaced by the helpers' bodies (as numba's ``inline="always"``
does for the compiled paths) and, optionally, a namespace's attributes bound as constants: the same
operations in the same order, so the same values bit for bit (``tests/test_eccentric_inline.py``
holds it), at the cost of one ``ast`` transform per process at import. On
:data:`lorentz_gym.eccentric.ECC_SCALAR`, ``advance`` is :func:`~lorentz_gym.eccentric.advance_eccentric`
with ``sincos_pair`` inlined and ``step_with_phase`` is
:func:`~lorentz_gym.eccentric.eccentric_step_with_phase` with ``eccentric_step`` and ``orbit_phase``
inlined, both with ECC_SCALAR bound.

A helper must be a plain function of positional parameters (those with defaults may be left out of a
call: the defaults are bound as constants), defined in the function's module, whose body is
assignments to names (or tuples of names) followed by ``return`` of a tuple; the calls replaced are the
statements ``t1, ..., tk = name(a1, ..., an)`` (any nesting depth), and an argument whose parameter the
helper does not use must be free of side effects (a name, a constant or arithmetic).
"""

from __future__ import annotations

import ast
import copy
import inspect
import itertools
import textwrap
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["inline_call"]

#: Expression nodes an unused argument may consist of (no calls, so no side effects to keep).
_PURE = (ast.Name, ast.Constant, ast.BinOp, ast.UnaryOp, ast.operator, ast.unaryop, ast.expr_context)


def _function_def(fn: Callable[..., Any]) -> ast.FunctionDef:
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    node = tree.body[0]
    if not isinstance(node, ast.FunctionDef):
        raise ValueError(f"{fn.__qualname__} is not a plain function definition")
    return node


class _Helper:
    """The parsed helper: parameters, the defaults' values, its assignments and its returned tuple."""

    def __init__(self, helper: Callable[..., Any]) -> None:
        node = _function_def(helper)
        args = node.args
        if args.posonlyargs or args.vararg or args.kwonlyargs or args.kwarg:
            raise ValueError(f"{helper.__qualname__} must take positional parameters only")
        self.params = [a.arg for a in args.args]
        defaults = helper.__defaults__ or ()
        self.n_required = len(self.params) - len(defaults)
        self.defaults = dict(zip(self.params[self.n_required :], defaults, strict=True))
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]  # the docstring
        *assigns, ret = body
        if not (isinstance(ret, ast.Return) and isinstance(ret.value, ast.Tuple)):
            raise ValueError(f"{helper.__qualname__} must end with `return` of a tuple")
        for stmt in assigns:
            if not (isinstance(stmt, ast.Assign) and all(_is_names(t) for t in stmt.targets)):
                raise ValueError(f"{helper.__qualname__}'s body must be assignments to names, then the return")
        self.assigns = assigns
        self.result = ret.value
        self.locals = {n.id for stmt in assigns for t in stmt.targets for n in ast.walk(t) if isinstance(n, ast.Name)}
        self.uses = {p: 0 for p in self.params}
        for stmt in body:
            for sub in ast.walk(stmt):
                if isinstance(sub, ast.Name) and sub.id in self.uses and isinstance(sub.ctx, ast.Load):
                    self.uses[sub.id] += 1


def _is_names(target: ast.expr) -> bool:
    """A name or a tuple of names (an assignment target the inliner can rename)."""
    if isinstance(target, ast.Tuple):
        return all(isinstance(t, ast.Name) for t in target.elts)
    return isinstance(target, ast.Name)


class _Substitute(ast.NodeTransformer):
    """Replace loads of names by expressions (fresh copies) and rename stores."""

    def __init__(self, loads: dict[str, ast.expr], stores: dict[str, str]) -> None:
        self.loads = loads
        self.stores = stores

    def visit_Name(self, node: ast.Name) -> ast.expr:
        if isinstance(node.ctx, ast.Load) and node.id in self.loads:
            return copy.deepcopy(self.loads[node.id])
        if isinstance(node.ctx, ast.Store) and node.id in self.stores:
            return ast.Name(self.stores[node.id], ast.Store())
        return node


class _Inliner(ast.NodeTransformer):
    def __init__(self, helpers: dict[str, _Helper]) -> None:
        self.helpers = helpers
        self.count = itertools.count()
        self.replaced = dict.fromkeys(helpers, 0)
        self.constants: dict[str, Any] = {}  # the defaults of parameters not passed, by their bound names

    def visit_Assign(self, node: ast.Assign) -> Any:
        call = node.value
        if not (
            isinstance(call, ast.Call)
            and isinstance(call.func, ast.Name)
            and call.func.id in self.helpers
            and not call.keywords
        ):
            return node
        name = call.func.id
        h = self.helpers[name]
        if not h.n_required <= len(call.args) <= len(h.params) or any(isinstance(a, ast.Starred) for a in call.args):
            raise ValueError(f"call of {name} with {len(call.args)} arguments, the helper takes {h.n_required}")
        k = next(self.count)
        out: list[ast.stmt] = []
        loads: dict[str, ast.expr] = {}
        for param in h.params[len(call.args) :]:  # not passed: the default, a constant
            const = f"_inline_{name}_{param}"
            self.constants[const] = h.defaults[param]
            loads[param] = ast.Name(const, ast.Load())
        for param, arg in zip(h.params, call.args, strict=False):
            if h.uses[param] == 0:
                if not all(isinstance(sub, _PURE) for sub in ast.walk(arg)):
                    raise ValueError(f"argument {ast.unparse(arg)!r} of an unused parameter may have side effects")
            elif h.uses[param] == 1 or isinstance(arg, (ast.Name, ast.Constant)):
                loads[param] = arg  # used once, or a name: substituted in place, evaluated where the helper does
            else:
                temp = f"_inline{k}_{param}"
                out.append(ast.Assign([ast.Name(temp, ast.Store())], arg))
                loads[param] = ast.Name(temp, ast.Load())
        stores = {local: f"_inline{k}_{local}" for local in h.locals}
        sub = _Substitute(loads, stores)
        for stmt in h.assigns:
            new = copy.deepcopy(stmt)
            new.value = sub.visit(new.value)  # the right-hand side with the caller's expressions
            new.targets = [sub.visit(t) for t in new.targets]
            out.append(new)
            for t in stmt.targets:  # later loads of the locals read the renamed variables
                for n in ast.walk(t):
                    if isinstance(n, ast.Name):
                        loads[n.id] = ast.Name(stores[n.id], ast.Load())
        out.append(ast.Assign(node.targets, sub.visit(copy.deepcopy(h.result))))
        self.replaced[name] += 1
        return [ast.copy_location(stmt, node) for stmt in out]


class _BindAttributes(ast.NodeTransformer):
    """Replace loads of ``owner.attr`` by the names of constants (recorded in ``bound``)."""

    def __init__(self, owner: str, namespace: Any) -> None:
        self.owner = owner
        self.namespace = namespace
        self.bound: dict[str, Any] = {}

    def visit_Attribute(self, node: ast.Attribute) -> ast.expr:
        self.generic_visit(node)
        if (
            isinstance(node.value, ast.Name)
            and node.value.id == self.owner
            and isinstance(node.ctx, ast.Load)
            and hasattr(self.namespace, node.attr)
        ):
            name = f"_bound_{self.owner}_{node.attr}"
            self.bound[name] = getattr(self.namespace, node.attr)
            return ast.Name(name, ast.Load())
        return node


def inline_call(
    fn: Callable[..., Any],
    helpers: Mapping[str, Callable[..., Any]],
    bind: tuple[str, Any] | None = None,
) -> Callable[..., Any]:
    """``fn`` with every statement ``t1, ..., tk = name(...)`` replaced by the body of ``helpers[name]``.

    The helpers must be of the form the module docstring describes and live in ``fn``'s module (their
    bodies are compiled with its globals); their parameters not passed in a call take their defaults.
    With ``bind = (parameter, namespace)``, the loads of ``parameter.attr`` in ``fn`` (and in the
    inlined bodies) become the constants ``namespace.attr``: the function specialised to that
    namespace, ``fn(..., parameter=namespace)``'s values with one attribute lookup fewer per use. The
    defaults and the bound constants are globals of the new function (a copy of ``fn``'s module
    globals with them added: a global load is cached, where keyword-only defaults would cost a lookup
    per call). Built from ``fn``'s source, compiled with those globals and ``fn``'s defaults; the line
    numbers are ``fn``'s, so tracebacks point into its source. Raises ``ValueError`` if a helper is
    never called so in ``fn`` or is not of the form described, ``OSError`` if a source is not available.
    """
    node = _function_def(fn)
    inliner = _Inliner({name: _Helper(helper) for name, helper in helpers.items()})
    node = inliner.visit(node)
    missing = [name for name, count in inliner.replaced.items() if count == 0]
    if missing:
        raise ValueError(f"{fn.__qualname__} has no statement `... = {missing[0]}(...)`")
    values = dict(inliner.constants)
    if bind is not None:
        binder = _BindAttributes(*bind)
        node.body = [binder.visit(stmt) for stmt in node.body]
        values.update(binder.bound)
    node.decorator_list = []
    module = ast.Module([node], type_ignores=[])
    ast.fix_missing_locations(module)
    ast.increment_lineno(module, fn.__code__.co_firstlineno - 1)
    scope = {**fn.__globals__, **values}
    exec(compile(module, inspect.getsourcefile(fn) or "<inline_call>", "exec"), scope)
    new = scope[node.name]
    new.__defaults__ = fn.__defaults__
    new.__kwdefaults__ = fn.__kwdefaults__
    new.__doc__ = fn.__doc__
    new.__qualname__ = fn.__qualname__
    new.__module__ = fn.__module__
    return new
