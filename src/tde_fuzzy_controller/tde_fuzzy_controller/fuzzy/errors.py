"""
:class:`FisError`: what is wrong with a FIS, as data (where, and why), not only as text.

The path names the field of :class:`~.config.FisConfig` that is wrong, so that each layer
can say it in its own words without parsing messages: ``FisConfig.validate`` says
``input set 'Zero': ...``, the ROS layer ``fis.input.Zero: ...``, a ``.fis`` reader the
line of the file.
"""

from __future__ import annotations

from typing import Optional, Sequence, Union

__all__ = ['FisError', 'FisFileError', 'PathItem', 'field_name']

#: One step of a field path: an attribute or set name (str), or an index (int).
PathItem = Union[str, int]


def field_name(path: Sequence[PathItem]) -> str:
    """
    Return a field path as FisConfig's own messages name it.

    ``()`` -> ``''`` (the FIS as a whole); ``('input', 'Zero')`` -> ``input set 'Zero'``;
    ``('rules', 3)`` -> ``rules[3]``; ``('input_range',)`` -> ``input_range``.
    """
    if not path:
        return ''
    head, *rest = path
    if head in ('input', 'output') and len(rest) == 1:
        return f'{head} set {rest[0]!r}'
    return str(head) + ''.join(f'[{v}]' if isinstance(v, int) else f'.{v}' for v in rest)


class FisError(ValueError):
    """
    A FIS configuration that cannot be used: the field path, the reason, and a subject.

    Attributes
    ----------
    path : tuple of (str or int)
        The field that is wrong: ``('input', 'Zero')`` (an input set by name),
        ``('rules', 3)`` (the rule at index 3), ``('input_range',)``; ``()`` for the FIS as
        a whole (the stability condition).
    reason : str
        Why, without the field's name.
    subject : str
        What stands at the path, where it helps to see it (a rule as ``'NB->PB'``), or ''.

    """

    def __init__(self, path: Sequence[PathItem], reason: str, subject: str = ''):
        # args carry the fields, so that the error pickles and copies like any other.
        super().__init__(tuple(path), reason, subject)
        self.path = tuple(path)
        self.reason = reason
        self.subject = subject

    def describe(self, where: str) -> str:
        """Return the message with the field named ``where`` ('' for the whole FIS)."""
        head = ' '.join(part for part in (where, self.subject) if part)
        return f'{head}: {self.reason}' if head else self.reason

    def __str__(self) -> str:
        return self.describe(field_name(self.path))


class FisFileError(FisError):
    """
    A FIS file (or text) that cannot be read: a :class:`FisError` that names the line.

    ``path`` is ``()`` for what is wrong with the text itself (syntax, what MATLAB can
    express and this FIS cannot), else the config field the line defines.

    Attributes
    ----------
    source : str
        The file's path, or '.fis text'.
    line : int or None
        1-based line number, None when no line is to blame (a missing section).

    """

    def __init__(self, source: str, line: Optional[int], path: Sequence[PathItem],
                 reason: str, subject: str = ''):
        super().__init__(path, reason, subject)
        self.args = (source, line, tuple(path), reason, subject)
        self.source = source
        self.line = line

    def __str__(self) -> str:
        at = f', line {self.line}' if self.line else ''
        return f'{self.source}{at}: {super().__str__()}'
