"""The base of every scenario section: unknown keys are errors, and no value changes type
silently (a boolean or a string is never a number, a number is never a boolean)."""

from __future__ import annotations

import typing
from typing import Literal

from pydantic import BaseModel, ConfigDict, field_validator

_STRICT = ConfigDict(extra="forbid", frozen=True)
_MAX_TEXT = 200  # characters of a value or key quoted in a message


def _shown(part: object, limit: int = _MAX_TEXT) -> str:
    """A location part, value or message made safe for one line: non-printable characters
    escaped, length capped."""
    s = str(part)
    if not s.isprintable():
        s = s.encode("unicode_escape", "backslashreplace").decode("ascii")
    return s if len(s) <= limit else s[: limit - 3] + "..."


_BOUND_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def allowed_range(model: type[BaseModel], loc: tuple) -> str | None:
    """The whole allowed range of the numeric field at ``loc`` of ``model``, e.g. ">= 1 and
    <= 100", from its declared bounds (pydantic names only the bound an input crossed), or None
    where the path does not lead through models to a field with bounds."""
    info = None
    for i, part in enumerate(loc):
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or part not in model.model_fields:
            return None
        info = model.model_fields[part]
        if i < len(loc) - 1:
            args = [a for a in typing.get_args(info.annotation) if a is not type(None)]
            model = args[0] if len(args) == 1 else info.annotation
    bounds = []
    for m in info.metadata if info is not None else ():
        for attr, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                bounds.append(f"{op} {v:g}" if isinstance(v, float) else f"{op} {v}")
    return " and ".join(bounds) or None


def error_message(model: type[BaseModel], err: dict) -> str:
    """The message of one of pydantic's errors for ``model``: our validators' own text without
    pydantic's prefix; for a numeric field with bounds, its whole allowed range (a value out of
    range: "must be >= 1 and <= 100, got 0"; not a number of the field's kind: pydantic's
    message and the range)."""
    if err["type"] == "value_error" and "error" in err.get("ctx", {}):
        return str(err["ctx"]["error"])
    allowed = allowed_range(model, tuple(err["loc"]))
    if allowed is None:
        return err["msg"]
    if err["type"] in _BOUND_ERRORS:
        return f"must be {allowed}, got {_shown(repr(err.get('input')), 60)}"
    return f"{err['msg']}; allowed {allowed}"


def _kinds(annotation) -> set:
    """The scalar kinds ('float', 'bool', 'int', 'str') a field annotation admits."""
    out = set()
    args = typing.get_args(annotation)
    if annotation is float:
        out.add("float")
    elif annotation is bool:
        out.add("bool")
    elif annotation is int:
        out.add("int")
    elif annotation is str:
        out.add("str")
    elif typing.get_origin(annotation) is Literal:
        out.add("str")
    for a in args:
        if a is not type(None) and typing.get_origin(annotation) is not Literal:
            out |= _kinds(a)
    return out


class StrictModel(BaseModel):
    """A scenario section: unknown keys are errors, and no value changes type silently (a
    boolean or a string is never a number, a number is never a boolean). Each field is checked
    on its own, so that every bad field of a file is reported, each under its dotted location."""

    model_config = _STRICT

    @field_validator("*", mode="before")
    @classmethod
    def _no_coercion(cls, value, info):
        f = cls.model_fields.get(info.field_name)
        if f is None:
            return value
        kinds = _kinds(f.annotation)
        values = value if isinstance(value, (list, tuple)) and "float" in kinds else [value]
        for v in values:
            if "float" in kinds and (isinstance(v, bool) or isinstance(v, str)):
                raise ValueError(f"{_shown(repr(v))} is not a number")
            if kinds == {"bool"} and not isinstance(v, bool):
                raise ValueError(f"{_shown(repr(v))} is not a boolean (write true or false)")
            if "str" in kinds and not kinds & {"float", "int", "bool"} and not isinstance(v, str):
                raise ValueError(f"{_shown(repr(v))} is not a string")
        return value
