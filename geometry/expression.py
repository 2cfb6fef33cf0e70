"""A small, safe expression language in one parameter ``t``.

Used by :class:`~geometry.parametric.ParametricCurve`. Text is tokenized and
parsed by hand into a tree of small node classes; nothing is ever passed to
Python's ``eval``/``compile``. From the one tree come

* numpy evaluation (vectorized; also works on complex arrays, which the
  tests use for complex-step differentiation),
* exact symbolic derivatives (:meth:`Node.derivative`, lightly simplified:
  constant folding, ``u*0``, ``u*1``, ``u+0``, ``u^1``, ...),
* GLSL 4.30 source (:meth:`Node.glsl`), and
* readable text (``str(node)``, re-parseable, minimal parentheses).

Grammar (precedence as in Python, lowest first)::

    sum     := product (('+' | '-') product)*
    product := unary (('*' | '/') unary)*
    unary   := ('-' | '+') unary | power
    power   := atom (('^' | '**') unary)?        # right-assoc: 2^3^2 = 2^9
    atom    := number | 't' | 'pi' | 'e' | function '(' args ')' | '(' sum ')'

so ``-t^2`` is ``-(t^2)`` and ``2^-1`` is ``0.5``. Numbers: ``3``, ``2.5``,
``.5``, ``1e-3``, ``6.02E+23``. Functions: sin cos tan exp log (natural)
sqrt abs sign (the derivative of abs) and pow(a, b) (same as ``a^b``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from .validation import GeometryError, describe

#: The single free variable.
PARAMETER = "t"
#: Named constants.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}
#: Functions of one argument; ``pow`` (two arguments) becomes a :class:`Power` node.
FUNCTIONS: dict[str, Callable] = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "sign": np.sign,
}
ALLOWED_FUNCTIONS = tuple(sorted(list(FUNCTIONS) + ["pow"]))
#: Deepest tree accepted (keeps every recursive walk far from Python's recursion limit).
MAX_DEPTH = 128
#: Deepest nesting of parentheses, signs and powers the (recursive) parser accepts.
MAX_NESTING = 64
#: Integer exponents up to this size are emitted to GLSL as exact repeated multiplication.
GLSL_INTEGER_POWER_LIMIT = 2**31 - 1


class ExpressionError(GeometryError):
    """A syntax or name error in an expression; ``field`` and 1-based ``column`` say where."""

    def __init__(
        self, field: str, message: str, source: str | None = None, column: int | None = None, detail: str = ""
    ):
        self.field = field
        self.column = column
        text = f"{field}: {message}"
        if column is not None:
            text += f" at column {column}"
        if detail:
            text += f"; {detail}"
        if column is not None and source is not None:
            shown, caret = _excerpt(source, column - 1)
            text += f"\n    {shown}\n    {' ' * caret}^"
        super().__init__(text)


#: Characters of an expression an error quotes around the place it points at (a long input is cut).
_EXCERPT_WIDTH = 72


def _excerpt(source: str, index: int) -> tuple[str, int]:
    """At most :data:`_EXCERPT_WIDTH` characters of ``source`` around ``index`` ("..." marking cuts) and
    the caret's offset in them."""
    if len(source) <= _EXCERPT_WIDTH:
        return source, index
    start = max(0, min(index - _EXCERPT_WIDTH // 2, len(source) - _EXCERPT_WIDTH))
    end = start + _EXCERPT_WIDTH
    head = "..." if start > 0 else ""
    tail = "..." if end < len(source) else ""
    return head + source[start:end] + tail, index - start + len(head)


# -- tree -------------------------------------------------------------------------------
# Printing precedence: higher binds tighter.
_SUM, _PRODUCT, _UNARY, _POWER, _ATOM = 1, 2, 3, 4, 5


class Node:
    """An expression tree node. Subclasses are immutable dataclasses (equal by structure).

    Trees may share subtrees (derivatives reuse their operands), so the
    drivers :meth:`evaluate` and :meth:`derivative` visit each distinct node
    once (memoized by identity); :attr:`size` counts nodes with repetition,
    which is what the printed text and the GLSL cost.
    """

    precedence = _ATOM

    def __post_init__(self) -> None:
        kids = self.children()
        object.__setattr__(self, "_size", 1 + sum(kid._size for kid in kids))
        object.__setattr__(self, "_height", 1 + max((kid._height for kid in kids), default=0))
        object.__setattr__(self, "_constant", not isinstance(self, Parameter) and all(kid._constant for kid in kids))

    # -- what each node kind provides --
    def _evaluate(self, t, ev: Callable[["Node"], object]):
        raise NotImplementedError

    def _derive(self, d: Callable[["Node"], "Node"]) -> "Node":
        raise NotImplementedError

    def glsl(self, powi: str) -> str:
        """GLSL expression in the float variable ``t``; ``powi`` names the integer-power helper."""
        raise NotImplementedError

    def children(self) -> tuple["Node", ...]:
        return ()

    # -- drivers --
    def evaluate(self, t):
        """Value at ``t`` (numpy array, broadcasting; constants give a scalar)."""
        memo: dict[int, object] = {}

        def ev(node: Node):
            key = id(node)
            if key not in memo:
                memo[key] = node._evaluate(t, ev)
            return memo[key]

        return ev(self)

    def derivative(self) -> "Node":
        """``d/dt`` of this node, simplified."""
        memo: dict[int, Node] = {}

        def d(node: Node) -> Node:
            key = id(node)
            if key not in memo:
                memo[key] = node._derive(d)
            return memo[key]

        return d(self)

    def walk(self) -> Iterator["Node"]:
        """Each distinct node once, depth first."""
        seen: set[int] = set()
        stack: list[Node] = [self]
        while stack:
            node = stack.pop()
            if id(node) in seen:
                continue
            seen.add(id(node))
            yield node
            stack.extend(node.children())

    @property
    def size(self) -> int:
        """Number of nodes of the tree, shared subtrees counted each time they occur."""
        return self._size

    def depth(self) -> int:
        """Height of the tree (a leaf is 1)."""
        return self._height

    def is_constant(self) -> bool:
        """True when ``t`` does not occur."""
        return self._constant

    def uses_integer_power(self) -> bool:
        """True when :meth:`glsl` will call the ``powi`` helper."""
        return any(isinstance(node, Power) and _integer_exponent(node.exponent) is not None for node in self.walk())


def _wrap(node: Node, minimum: int) -> str:
    """``str(node)``, parenthesized when it binds looser than ``minimum``."""
    text = str(node)
    return f"({text})" if node.precedence < minimum else text


def _format_number(value: float) -> str:
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def _glsl_float(value: float) -> str:
    """A GLSL float literal with the full float64 digits (the compiler rounds to float32)."""
    if value.is_integer() and abs(value) < 1e15:
        text = f"{int(value)}.0"
    else:
        text = repr(float(value))
        if "." not in text and "e" not in text:
            text += ".0"
    return f"({text})" if value < 0 else text


@dataclass(frozen=True)
class Number(Node):
    value: float

    @property
    def precedence(self) -> int:  # a negative literal prints as "-2": unary level
        return _UNARY if self.value < 0 else _ATOM

    def _evaluate(self, t, ev):
        return np.float64(self.value)

    def _derive(self, d) -> Node:
        return ZERO

    def glsl(self, powi: str) -> str:
        return _glsl_float(self.value)

    def __str__(self) -> str:
        return _format_number(self.value)


@dataclass(frozen=True)
class Constant(Node):
    name: str

    @property
    def value(self) -> float:
        return CONSTANTS[self.name]

    def _evaluate(self, t, ev):
        return np.float64(self.value)

    def _derive(self, d) -> Node:
        return ZERO

    def glsl(self, powi: str) -> str:
        return _glsl_float(self.value)

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Parameter(Node):
    def _evaluate(self, t, ev):
        return t

    def _derive(self, d) -> Node:
        return ONE

    def glsl(self, powi: str) -> str:
        return PARAMETER

    def __str__(self) -> str:
        return PARAMETER


@dataclass(frozen=True)
class Negate(Node):
    operand: Node
    precedence = _UNARY

    def children(self):
        return (self.operand,)

    def _evaluate(self, t, ev):
        return -ev(self.operand)

    def _derive(self, d) -> Node:
        return negate(d(self.operand))

    def glsl(self, powi: str) -> str:
        return f"(-{self.operand.glsl(powi)})"

    def __str__(self) -> str:
        # "-(-t)" rather than "--t": a nested sign reads better parenthesized.
        return "-" + _wrap(self.operand, _UNARY + 1)


@dataclass(frozen=True)
class _Binary(Node):
    left: Node
    right: Node
    symbol = "?"

    def children(self):
        return (self.left, self.right)

    def glsl(self, powi: str) -> str:
        return f"({self.left.glsl(powi)} {self.symbol} {self.right.glsl(powi)})"

    def __str__(self) -> str:
        # Left-associative: the right operand needs parentheses at equal precedence.
        spaced = self.precedence == _SUM
        joiner = f" {self.symbol} " if spaced else self.symbol
        return _wrap(self.left, self.precedence) + joiner + _wrap(self.right, self.precedence + 1)


@dataclass(frozen=True)
class Add(_Binary):
    symbol = "+"
    precedence = _SUM

    def _evaluate(self, t, ev):
        return ev(self.left) + ev(self.right)

    def _derive(self, d) -> Node:
        return add(d(self.left), d(self.right))


@dataclass(frozen=True)
class Subtract(_Binary):
    symbol = "-"
    precedence = _SUM

    def _evaluate(self, t, ev):
        return ev(self.left) - ev(self.right)

    def _derive(self, d) -> Node:
        return subtract(d(self.left), d(self.right))


@dataclass(frozen=True)
class Multiply(_Binary):
    symbol = "*"
    precedence = _PRODUCT

    def _evaluate(self, t, ev):
        return ev(self.left) * ev(self.right)

    def _derive(self, d) -> Node:
        # (u v)' = u' v + u v'
        u, v = self.left, self.right
        return add(multiply(d(u), v), multiply(u, d(v)))


@dataclass(frozen=True)
class Divide(_Binary):
    symbol = "/"
    precedence = _PRODUCT

    def _evaluate(self, t, ev):
        return ev(self.left) / ev(self.right)

    def _derive(self, d) -> Node:
        # (u / v)' = u'/v - u v' / v^2  (collapses to u'/v for a constant v)
        u, v = self.left, self.right
        return subtract(divide(d(u), v), divide(multiply(u, d(v)), power(v, Number(2.0))))


def _integer_exponent(exponent: Node) -> int | None:
    """The exponent as an int when it is a constant integer small enough for ``powi``."""
    value = _constant_value(exponent)
    if value is None or not float(value).is_integer() or abs(value) > GLSL_INTEGER_POWER_LIMIT:
        return None
    return int(value)


@dataclass(frozen=True)
class Power(Node):
    base: Node
    exponent: Node
    precedence = _POWER

    def children(self):
        return (self.base, self.exponent)

    def _evaluate(self, t, ev):
        return np.power(ev(self.base), ev(self.exponent))

    def _derive(self, d) -> Node:
        u, v = self.base, self.exponent
        if v.is_constant():  # (u^c)' = c u^(c-1) u'
            return multiply(multiply(v, power(u, subtract(v, ONE))), d(u))
        if u.is_constant():  # (a^v)' = a^v log(a) v'
            return multiply(multiply(self, call("log", u)), d(v))
        # (u^v)' = u^v (v' log(u) + v u' / u)
        return multiply(self, add(multiply(d(v), call("log", u)), divide(multiply(v, d(u)), u)))

    def glsl(self, powi: str) -> str:
        # GLSL's pow(x, y) is undefined for x < 0; integer exponents use the
        # exact, sign-correct repeated-squaring helper instead.
        n = _integer_exponent(self.exponent)
        if n is not None:
            return f"{powi}({self.base.glsl(powi)}, {n})"
        return f"pow({self.base.glsl(powi)}, {self.exponent.glsl(powi)})"

    def __str__(self) -> str:
        # Right-associative; the exponent is parsed as a unary, so -x needs no parentheses there.
        return _wrap(self.base, _ATOM) + "^" + _wrap(self.exponent, _UNARY)


@dataclass(frozen=True)
class Call(Node):
    function: str
    argument: Node

    def children(self):
        return (self.argument,)

    def _evaluate(self, t, ev):
        return FUNCTIONS[self.function](ev(self.argument))

    def _derive(self, d) -> Node:
        u = self.argument
        du = d(u)
        name = self.function
        if name == "sin":
            return multiply(du, call("cos", u))
        if name == "cos":
            return negate(multiply(du, call("sin", u)))
        if name == "tan":  # 1 / cos^2
            return divide(du, power(call("cos", u), Number(2.0)))
        if name == "exp":
            return multiply(du, self)
        if name == "log":
            return divide(du, u)
        if name == "sqrt":
            return divide(du, multiply(Number(2.0), self))
        if name == "abs":
            return multiply(du, call("sign", u))
        # sign: piecewise constant, derivative 0 wherever it exists.
        return ZERO

    def glsl(self, powi: str) -> str:
        return f"{self.function}({self.argument.glsl(powi)})"

    def __str__(self) -> str:
        return f"{self.function}({self.argument})"


ZERO = Number(0.0)
ONE = Number(1.0)


# -- simplifying constructors (used by differentiation) -----------------------------------------------
def _constant_value(node: Node) -> float | None:
    """The value of a subtree without ``t`` (e.g. ``-2`` or ``pi/2``), if finite; else None."""
    if isinstance(node, (Number, Constant)):
        return node.value
    if isinstance(node, Parameter) or not node.is_constant():
        return None
    with np.errstate(all="ignore"):
        value = float(node.evaluate(np.float64(0.0)))
    return value if math.isfinite(value) else None


def _folded(value) -> Node | None:
    """A Number for a finite folded value; None (keep the node) for nan/inf."""
    value = float(value)
    return Number(value) if math.isfinite(value) else None


def _fold(operation: Callable, *operands: Node) -> Node | None:
    values = [_constant_value(node) for node in operands]
    if any(value is None for value in values):
        return None
    with np.errstate(all="ignore"):
        return _folded(operation(*(np.float64(value) for value in values)))


def negate(u: Node) -> Node:
    folded = _fold(np.negative, u)
    if folded is not None:
        return folded
    if isinstance(u, Negate):
        return u.operand
    if isinstance(u, Multiply) and _constant_value(u.left) is not None:
        return multiply(negate(u.left), u.right)  # -(c w) = (-c) w
    return Negate(u)


def add(u: Node, v: Node) -> Node:
    folded = _fold(np.add, u, v)
    if folded is not None:
        return folded
    if u == ZERO:
        return v
    if v == ZERO:
        return u
    if isinstance(v, Negate):
        return subtract(u, v.operand)
    if _constant_value(v) is not None and _constant_value(v) < 0:
        return subtract(u, Number(-_constant_value(v)))
    return Add(u, v)


def subtract(u: Node, v: Node) -> Node:
    folded = _fold(np.subtract, u, v)
    if folded is not None:
        return folded
    if v == ZERO:
        return u
    if u == ZERO:
        return negate(v)
    if isinstance(v, Negate):
        return add(u, v.operand)
    if _constant_value(v) is not None and _constant_value(v) < 0:
        return add(u, Number(-_constant_value(v)))
    return Subtract(u, v)


def _literal(node: Node) -> Node:
    """A constant subtree such as ``1/2`` as one Number (kept when not finite)."""
    if isinstance(node, (Number, Constant)):
        return node
    value = _constant_value(node)
    return node if value is None else Number(value)


def multiply(u: Node, v: Node) -> Node:
    u, v = _literal(u), _literal(v)
    folded = _fold(np.multiply, u, v)
    if folded is not None:
        return folded
    if u == ZERO or v == ZERO:
        return ZERO
    if _constant_value(v) is not None and _constant_value(u) is None:
        u, v = v, u  # constant factor first
    if u == ONE:
        return v
    if u == Number(-1.0):
        return negate(v)
    if isinstance(u, Negate) and isinstance(v, Negate):
        return multiply(u.operand, v.operand)
    if isinstance(v, Negate):
        return negate(multiply(u, v.operand))
    if isinstance(u, Negate):
        return negate(multiply(u.operand, v))
    if _constant_value(u) is not None and isinstance(v, Multiply) and _constant_value(v.left) is not None:
        merged = _fold(np.multiply, u, v.left)  # c1 (c2 w) = (c1 c2) w
        if merged is not None:
            return multiply(merged, v.right)
    return Multiply(u, v)


def divide(u: Node, v: Node) -> Node:
    if _constant_value(v) != 0.0:
        folded = _fold(np.divide, u, v)
        if folded is not None:
            return folded
    if u == ZERO:
        return ZERO
    if v == ONE:
        return u
    return Divide(u, v)


def power(u: Node, v: Node) -> Node:
    folded = _fold(np.power, u, v)
    if folded is not None:
        return folded
    if v == ONE:
        return u
    if v == ZERO:
        return ONE
    return Power(u, v)


def call(function: str, u: Node) -> Node:
    folded = _fold(FUNCTIONS[function], u)
    return folded if folded is not None else Call(function, u)


# -- tokenizer ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Token:
    kind: str  # "number", "name", "op", "end"
    text: str
    column: int  # 1-based

    def describe(self) -> str:
        return "end of expression" if self.kind == "end" else describe(self.text)


_OPERATORS = ("**", "+", "-", "*", "/", "^", "(", ")", ",")


def _tokenize(source: str, field: str) -> list[_Token]:
    tokens: list[_Token] = []
    i, n = 0, len(source)
    while i < n:
        ch = source[i]
        if ch in " \t":
            i += 1
            continue
        start = i
        if ch.isdigit() or (ch == "." and i + 1 < n and source[i + 1].isdigit()):
            while i < n and source[i].isdigit():
                i += 1
            if i < n and source[i] == ".":
                i += 1
                while i < n and source[i].isdigit():
                    i += 1
            if i < n and source[i] in "eE":
                j = i + 1
                if j < n and source[j] in "+-":
                    j += 1
                if j < n and source[j].isdigit():
                    while j < n and source[j].isdigit():
                        j += 1
                    i = j
                elif j < n and (source[j].isalpha() or source[j] == "_") and source[i + 1] not in "+-":
                    pass  # "2e" followed by a name: leave "e..." for the name rule (reported below)
                else:
                    raise ExpressionError(
                        field, f"malformed number {describe(source[start:j])}", source, start + 1, "an exponent needs digits"
                    )
            tokens.append(_Token("number", source[start:i], start + 1))
            continue
        if ch.isalpha() or ch == "_":
            while i < n and (source[i].isalnum() or source[i] == "_"):
                i += 1
            tokens.append(_Token("name", source[start:i], start + 1))
            continue
        for op in _OPERATORS:
            if source.startswith(op, i):
                tokens.append(_Token("op", op, start + 1))
                i += len(op)
                break
        else:
            raise ExpressionError(field, f"unexpected character {ch!r}", source, start + 1)
    tokens.append(_Token("end", "", n + 1))
    return tokens


# -- parser ------------------------------------------------------------------------------------------------
class _Parser:
    """Recursive descent over the grammar in the module docstring."""

    def __init__(self, source: str, field: str):
        self.source = source
        self.field = field
        self.tokens = _tokenize(source, field)
        self.position = 0
        self.nesting = 0

    @property
    def current(self) -> _Token:
        return self.tokens[self.position]

    def error(self, message: str, token: _Token, detail: str = "") -> ExpressionError:
        return ExpressionError(self.field, message, self.source, token.column, detail)

    def advance(self) -> _Token:
        token = self.current
        self.position += 1
        return token

    def accept(self, *ops: str) -> _Token | None:
        if self.current.kind == "op" and self.current.text in ops:
            return self.advance()
        return None

    def expect(self, op: str) -> _Token:
        token = self.accept(op)
        if token is None:
            raise self.error(f"expected {op!r}, found {self.current.describe()}", self.current)
        return token

    def parse(self) -> Node:
        if self.current.kind == "end":
            raise ExpressionError(self.field, "empty expression; write an expression in t, e.g. 't - sin(t)'")
        node = self.sum()
        if self.current.kind != "end":
            token = self.current
            hint = ""
            if token.kind in ("number", "name") or token.text == "(":
                hint = "missing operator? write '*' for multiplication, e.g. '2*t'"
            raise self.error(f"unexpected {token.describe()}", token, hint)
        return node

    def nested(self, parse: Callable[[], Node], token: _Token) -> Node:
        self.nesting += 1
        if self.nesting > MAX_NESTING:
            raise self.error(f"expression nested too deeply (more than {MAX_NESTING} levels)", token)
        try:
            return parse()
        finally:
            self.nesting -= 1

    def sum(self) -> Node:
        node = self.product()
        while (token := self.accept("+", "-")) is not None:
            right = self.product()
            node = Add(node, right) if token.text == "+" else Subtract(node, right)
        return node

    def product(self) -> Node:
        node = self.unary()
        while (token := self.accept("*", "/")) is not None:
            right = self.unary()
            node = Multiply(node, right) if token.text == "*" else Divide(node, right)
        return node

    def unary(self) -> Node:
        token = self.accept("-", "+")
        if token is None:
            return self.power()
        operand = self.nested(self.unary, token)
        return Negate(operand) if token.text == "-" else operand

    def power(self) -> Node:
        base = self.atom()
        token = self.accept("^", "**")
        if token is None:
            return base
        return Power(base, self.nested(self.unary, token))

    def atom(self) -> Node:
        token = self.current
        if token.kind == "number":
            self.advance()
            return Number(float(token.text))
        if token.kind == "name":
            self.advance()
            return self.name(token)
        if token.kind == "op" and token.text == "(":
            self.advance()
            node = self.nested(self.sum, token)
            closing = self.current
            if self.accept(")") is None:
                raise self.error(
                    f"expected ')' to close the '(' at column {token.column}, found {closing.describe()}", closing
                )
            return node
        raise self.error(f"unexpected {token.describe()}", token)

    def name(self, token: _Token) -> Node:
        name = token.text
        is_call = self.current.kind == "op" and self.current.text == "("
        if name == PARAMETER or name in CONSTANTS:
            if is_call:
                raise self.error(f"{describe(name)} is not a function", self.current, f"write '*' to multiply, e.g. '{name}*(...)'")
            return Parameter() if name == PARAMETER else Constant(name)
        if name not in ALLOWED_FUNCTIONS:
            kind = "function" if is_call else "name"
            raise self.error(
                f"unknown {kind} {describe(name)}",
                token,
                f"allowed: the parameter 't', the constants {', '.join(sorted(CONSTANTS))} "
                f"and the functions {', '.join(ALLOWED_FUNCTIONS)}",
            )
        if not is_call:
            raise self.error(f"function {describe(name)} needs an argument in parentheses", token, f"e.g. '{name}(t)'")
        opening = self.advance()
        arguments = [self.nested(self.sum, opening)]
        while self.accept(",") is not None:
            arguments.append(self.nested(self.sum, opening))
        closing = self.current
        if self.accept(")") is None:
            raise self.error(
                f"expected ')' to close the call of {describe(name)} at column {opening.column}, found {closing.describe()}",
                closing,
            )
        wanted = 2 if name == "pow" else 1
        if len(arguments) != wanted:
            raise self.error(f"{name} takes {wanted} argument(s), got {len(arguments)}", token)
        if name == "pow":
            return Power(arguments[0], arguments[1])
        return Call(name, arguments[0])


def parse_expression(source: str, field: str = "expression") -> Node:
    """Parse ``source`` into a :class:`Node`; errors are :class:`ExpressionError` naming ``field``.

    Line breaks and other control characters are rejected, so an expression
    always fits on one line of an error message (and of a GLSL comment).
    """
    if not isinstance(source, str):
        raise ExpressionError(field, f"expected an expression string, got {type(source).__name__} {describe(source)}")
    node = _Parser(source, field).parse()
    height = node.depth()
    if height > MAX_DEPTH:
        raise ExpressionError(field, f"expression too deep to evaluate ({height} levels > {MAX_DEPTH}); simplify it")
    return node


def parse_constant(source, field: str) -> float:
    """A finite constant: a real number, or an expression string without ``t`` (e.g. ``"2*pi"``)."""
    if isinstance(source, str):
        node = parse_expression(source, field)
        if not node.is_constant():
            raise ExpressionError(field, f"must be a constant expression (no 't'), got {describe(source)}")
        with np.errstate(all="ignore"):
            value = float(node.evaluate(np.float64(0.0)))
    elif isinstance(source, (int, float, np.integer, np.floating)) and not isinstance(source, bool):
        value = float(source)
    else:
        raise ExpressionError(field, f"expected a number or a constant expression string, got {describe(source)}")
    if not math.isfinite(value):
        raise ExpressionError(field, f"is not finite ({value!r}); give a finite number")
    return value
