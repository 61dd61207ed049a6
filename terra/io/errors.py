"""The one error type for bad input, carrying where it is and what is allowed.

Callers read the attributes (``row``, ``column``, ``value``, ``allowed``), never the text.
In a notebook an :class:`InputError` shows as one line, not a traceback.

>>> err = InputError("> 0 kgf", column="load [kgf]", value="0", row=3)
>>> str(err)
"row 3: load [kgf]: '0' is not allowed; allowed: > 0 kgf"
>>> err.row, err.column, err.value
(3, 'load [kgf]', '0')
>>> str(InputError("a value, or a tire id that supplies it", column="load", row=2))
'row 2: load: missing; allowed: a value, or a tire id that supplies it'
"""

ECHO_LIMIT = 200
"""Characters of a user's value that a message repeats; the rest is cut (a 50 MB line, a
YAML alias bomb or a file of NUL bytes must not flood the terminal or an ``error`` cell)."""


def echo(value, limit=ECHO_LIMIT):
    r"""A value as a message may repeat it: its text, at most ``limit`` characters shown.

    Characters that do not print (NUL, line breaks, tabs, ...) are shown escaped, as
    Python writes them, and count as what they show.

    >>> echo("abc"), echo("a\x00b\n")
    ('abc', 'a\\x00b\\n')
    >>> echo("x" * 205, limit=5)
    'xxxxx… (200 characters cut)'
    """
    text = value if isinstance(value, str) else str(value)
    shown, cut = _cut(text, limit, _printable)
    return shown + _cut_note(cut)


def quoted(value, limit=ECHO_LIMIT):
    """``repr`` of a value's text, cut as :func:`echo` cuts it (the quotes not counted).

    >>> print(quoted("2 600"), quoted("it's"), quoted("y" * 250)[-27:])
    '2 600' "it's" yyyyy'… (50 characters cut)
    """
    text = value if isinstance(value, str) else str(value)
    if len(text) <= limit:
        whole = repr(text)
        if len(whole) <= limit + 2:
            return whole
    shown, cut = _cut(text, limit, _printable)
    return f"'{shown}'{_cut_note(cut)}"


def _cut(text, limit, show):
    """(what of ``text`` fits in ``limit`` characters once shown, how many are left out)."""
    pieces, size = [], 0
    for i, ch in enumerate(text):
        piece = show(ch)
        if size + len(piece) > limit:
            return "".join(pieces), len(text) - i
        pieces.append(piece)
        size += len(piece)
    return "".join(pieces), 0


def _printable(ch):
    return ch if ch.isprintable() else repr(ch)[1:-1]


def _cut_note(cut):
    return f"… ({cut} characters cut)" if cut else ""


MISSING = type("Missing", (), {"__repr__": lambda self: "MISSING"})()
"""Marks a value that was not given at all (distinct from a zero or a blank string)."""


class InputError(ValueError):
    """Bad input from a user: a file, a row, a column, a value, or a parameter.

    Parameters
    ----------
    allowed : str
        What would be accepted, in the user's terms (units as the column has them).
    column : str, optional
        The column header as written, or the input's name.
    value : object, optional
        The value as written; :data:`MISSING` (default) when none was given.
    row : int, optional
        Data row, numbered from 1 as a spreadsheet user counts them below the header.
    path : str, optional
        The file.
    problem : str, optional
        Replaces "'value' is not allowed" when something else is wrong (e.g. "no unit").
    """

    def __init__(self, allowed, *, column=None, value=MISSING, row=None, path=None,
                 problem=None):
        self.allowed, self.column, self.value = allowed, column, value
        self.row, self.path, self.problem = row, path, problem
        super().__init__(self._text())

    @property
    def field(self):
        """The input's name (the column header without its unit)."""
        return (self.column or "").partition("[")[0].strip()

    def where(self):
        """``path: row N: column`` for the parts that are known."""
        # the column comes from the file, and is cut as a value is; the path is the user's
        parts = [str(self.path) if self.path else None,
                 self.row is not None and f"row {self.row}",
                 echo(self.column) if self.column else None]
        parts = [p for p in parts if p]
        return ": ".join(parts)

    def _text(self):
        if self.problem:
            what = self.problem
        elif self.value is MISSING:
            what = "missing"
        else:
            what = f"{quoted(_written(self.value))} is not allowed"
        where = self.where()
        return f"{where + ': ' if where else ''}{what}; allowed: {self.allowed}"

    def at(self, *, row=None, path=None):
        """The same error, placed at a row and/or in a file."""
        return type(self)(self.allowed, column=self.column, value=self.value,
                          row=self.row if row is None else row,
                          path=self.path if path is None else path, problem=self.problem)

    def _render_traceback_(self):
        return [f"{type(self).__name__}: {self}"]


class TableError(InputError):
    """A file that cannot be read at all (no row can be used): type, sheet, header."""


class ParameterError(InputError):
    """A run's parameter not allowed (an option, a notebook parameter): one line,
    ``name = value is not allowed; allowed: ...``, as the user set it."""

    def _text(self):
        return (f"{self.column} = {echo(_written(self.value))} is not allowed; "
                f"allowed: {self.allowed}")


def _written(value):
    """A value as the user wrote it: text as is, numbers without a trailing '.0'."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    return value if isinstance(value, str) else str(value)

