"""Errors that the command line reports as one line on stderr with exit code 2."""

import reprlib


class InputError(ValueError):
    """Bad user input: a file, an item in it, or an argument.

    The message is a single line that names the source and the item, for example
    ``map.json: obstacle 12 is self-intersecting``.
    """


_SHOWN = reprlib.Repr()
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict = 3, 6, 4
_SHOWN.maxstring = _SHOWN.maxlong = _SHOWN.maxother = 40


def shown(value: object) -> str:
    """A short repr of a bad input value for a one-line message: nesting, long lists and strings cut."""
    return _SHOWN.repr(value)
