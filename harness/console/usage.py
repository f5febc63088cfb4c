"""How the `harness` CLI reports usage errors and shows its options, whatever click Typer uses
(its own bundled copy since Typer 0.29, the `click` package before).

- a usage error (unknown command or option, a bad type, a missing value) is one line,
  `error: ... (see: harness run -h)`, exit code 2, with "did you mean" where a name is close;
  every unknown option of the command line is named at once, not one per try
- boolean flags show no value placeholder in `--help` (Typer 0.29 prints `<bool>`)
"""

from __future__ import annotations

import re
from typing import Any

from harness.errors import close_matches


def _click_modules() -> list[Any]:
    modules = []
    try:
        from typer import _click as bundled  # Typer >= 0.29

        modules.append(bundled)
    except ImportError:
        pass
    try:
        import click

        modules.append(click)
    except ImportError:
        pass
    return modules


def usage_error_types() -> tuple[type[BaseException], ...]:
    return tuple(module.exceptions.ClickException for module in _click_modules())


def _is(exc: BaseException, name: str) -> bool:
    return any(cls.__name__ == name for cls in type(exc).__mro__)


def _command_path(exc: BaseException) -> str:
    ctx = getattr(exc, "ctx", None)
    return ctx.command_path if ctx is not None else "harness"


def _options_of(ctx: Any) -> list[str]:
    names: list[str] = []
    while ctx is not None:
        for param in ctx.command.params:
            names += list(getattr(param, "opts", [])) + list(getattr(param, "secondary_opts", []))
        names += list(ctx.help_option_names)
        ctx = ctx.parent
    return names


def unknown_options(exc: BaseException, args: list[str]) -> list[str]:
    """Every option on the command line that the failing command (and its parents) do not take."""
    known = set(_options_of(exc.ctx))  # type: ignore[attr-defined]
    unknown = []
    for token in args:
        if token == "--":
            break
        name = token.split("=", 1)[0]
        if name.startswith("-") and not re.fullmatch(r"-\d.*", name) and name not in known and name not in unknown:
            unknown.append(name)
    return unknown or [str(getattr(exc, "option_name", "") or "?")]


def usage_error_line(exc: BaseException, args: list[str]) -> str:
    """The one line for a click usage error ("" for a bare `harness`: its help is the answer)."""
    path = _command_path(exc)
    if _is(exc, "NoArgsIsHelpError"):
        return exc.format_message().strip()  # type: ignore[attr-defined]  (Typer has printed the help already)
    if _is(exc, "NoSuchOption") and getattr(exc, "ctx", None) is not None:
        known = [o for o in _options_of(exc.ctx) if o.startswith("--")]  # type: ignore[attr-defined]
        parts = []
        for name in unknown_options(exc, args):
            matches = close_matches(name, known)
            parts.append(name + (f" (did you mean {' or '.join(matches)}?)" if matches else ""))
        what = "unknown option" + ("s " if len(parts) > 1 else " ")
        return f"error: {what}{', '.join(parts)} for {path} (see: {path} -h)"
    message = " ".join(exc.format_message().split())  # type: ignore[attr-defined]
    message = message.replace("No such command", "unknown command").replace(". Did you mean", ": did you mean").replace(" Did you mean", ": did you mean")
    return f"error: {message} (see: {path} -h)"


def with_plain_help(command: Any) -> Any:
    """Boolean flags get no value placeholder in the help (Typer 0.29 shows `<bool>`)."""
    for param in getattr(command, "params", []):
        if getattr(param, "is_flag", False) and not getattr(param, "count", False) and param.metavar is None:
            param.metavar = ""
    make_help_option = command.get_help_option  # -h/--help is made per context, not a param

    def plain_help_option(ctx: Any) -> Any:
        option = make_help_option(ctx)
        if option is not None and option.metavar is None:
            option.metavar = ""
        return option

    command.get_help_option = plain_help_option
    for sub in (getattr(command, "commands", None) or {}).values():
        with_plain_help(sub)
    return command
