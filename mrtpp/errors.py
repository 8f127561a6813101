"""Errors that the command line reports as one line on stderr with exit code 2."""


class InputError(ValueError):
    """Bad user input: a file, an item in it, or an argument.

    The message is a single line that names the source and the item, for example
    ``map.json: obstacle 12 is self-intersecting``.
    """
