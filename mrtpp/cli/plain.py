"""Plain help for every group and command: ``-h`` beside ``--help``, values named ``INT``, ``FLOAT``,
``NAME``, ``FILE`` (or the metavar an option gives), flags with no value at all, arguments without braces.

Typer 0.29.4 shows every parameter's type in angle brackets, flags included (``--quick <bool>``,
``--help <bool>``): its rich help (``typer.rich_utils._print_options_panel``) asks every parameter for
``display_type_rich``, and :class:`typer.core.TyperOption` answers ``<type>`` whenever it has no metavar,
for a flag too; :class:`typer.core.TyperArgument` answers ``<type>`` even beside its metavar, and its
usage shows a required argument as ``{SPEC}``. Typer builds those parameter objects itself
(``typer.main._get_param``, with no hook for another class), so the command and group classes here
turn each one into :class:`PlainOption` or :class:`PlainArgument`, subclasses that change only what
help shows. :class:`PlainTyper` makes every group and command of mrtpp one of those classes. A default
told in words may be a :class:`DeferredDefault`, worked out when the command is built (the command line
runs, or its help is shown), not when its module is imported.
"""

from __future__ import annotations

from typing import Any, Callable, get_args, get_origin

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

HELP_SETTINGS = {"help_option_names": ["-h", "--help"]}
"""The context settings of every group (its commands inherit them): ``-h`` and ``--help``."""
TYPE_METAVARS = {int: "INT", float: "FLOAT", str: "NAME"}
"""The metavar of a value by its type, for an option that gives none (a path is a ``FILE``)."""


def value_metavar(option: TyperOption) -> str:
    """``INT``, ``FLOAT``, ``NAME`` or ``FILE`` from the option's annotation (a list's by its items)."""
    descriptor = option.type_descriptor
    if descriptor.is_path:
        return "FILE"
    annotation = descriptor.annotation
    if get_origin(annotation) is list:
        annotation = get_args(annotation)[0]
    return TYPE_METAVARS.get(annotation, "VALUE")


class PlainOption(TyperOption):
    """An option whose help shows no value for a flag, else its metavar or :func:`value_metavar`."""

    def display_type_rich(self, ctx: Any) -> str | None:
        if self.is_flag or self.count:
            return None
        return self.metavar if self.metavar is not None else value_metavar(self)

    def _get_default_string(self, *, ctx: Any, show_default_is_str: bool, default_value: Any) -> str:
        """A default told in words (``show_default="all cores"``) as it is, without Typer's parentheses."""
        if show_default_is_str:
            return str(self.show_default)
        return super()._get_default_string(ctx=ctx, show_default_is_str=False, default_value=default_value)


class PlainArgument(TyperArgument):
    """An argument shown by its metavar alone, ``SPEC`` when required and ``[SPEC]`` when not."""

    def display_type_rich(self, ctx: Any) -> str | None:
        return None  # the name column shows the metavar already

    def _usage_display_name(self) -> str:
        name = self.metavar or self.name.upper()
        if self.nargs != 1 and not name.endswith("..."):
            name += "..."
        return name if self.required else f"[{name}]"


class DeferredDefault:
    """An option's ``show_default`` whose words come from ``text()`` when its command is built
    (:class:`PlainParams`): a default read from a file, which importing the command's module must not read."""

    def __init__(self, text: Callable[[], str]) -> None:
        self.text = text


PLAIN_CLASSES = {TyperOption: PlainOption, TyperArgument: PlainArgument}


def plain(param):
    """``param`` as its plain class: the same object, since the plain classes hold no state of their own."""
    param.__class__ = PLAIN_CLASSES.get(type(param), type(param))
    return param


def reflowed(text: str) -> str:
    """``text`` with each paragraph's lines joined into one, so the terminal wraps it (Typer's rich help
    keeps a docstring's line breaks); a paragraph of list items (``-``, ``*``) or indented lines stays."""
    paragraphs = []
    for paragraph in text.split("\n\n"):
        lines = paragraph.strip("\n").split("\n")
        kept = any(line.lstrip().startswith(("- ", "* ")) or line.startswith(" ") for line in lines[1:])
        paragraphs.append(paragraph if kept else " ".join(line.strip() for line in lines))
    return "\n\n".join(paragraphs)


class PlainParams:
    """What a plain command and group share: their parameters and their help option made plain (each
    :class:`DeferredDefault` replaced by its words), their help text reflowed."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        for param in self.params:
            plain(param)
            if isinstance(getattr(param, "show_default", None), DeferredDefault):
                param.show_default = param.show_default.text()
        if self.help:
            self.help = reflowed(self.help)

    def get_help_option(self, ctx: Any):
        option = super().get_help_option(ctx)
        return option if option is None else plain(option)


class PlainCommand(PlainParams, TyperCommand):
    """A Typer command with plain help."""


class PlainGroup(PlainParams, TyperGroup):
    """A Typer group with plain help."""


class PlainTyper(typer.Typer):
    """A :class:`typer.Typer` whose group is a :class:`PlainGroup`, answering ``-h`` and ``--help``, and
    whose commands are :class:`PlainCommand` unless one asks for another class."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(cls=PlainGroup, context_settings=HELP_SETTINGS, **kwargs)

    def command(self, *args: Any, **kwargs: Any):
        kwargs.setdefault("cls", PlainCommand)
        return super().command(*args, **kwargs)
