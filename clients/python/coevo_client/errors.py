"""Exceptions: one class per gRPC status code the coevo server returns.

The server's message names the field first ("spec.generations: ...", "results[0].distance_cm:
..."); it is the exception's text, unchanged, and `field` holds that leading name.
"""
from __future__ import annotations

import re
from typing import Any, Dict, Optional, Type

import grpc

_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_.\[\]]*):")


class CoevoError(Exception):
    """Any error of a coevo call. `code` is the grpc.StatusCode (None for client-side errors),
    `message` the server's message, `field` the field it names (or None)."""

    code: Optional[grpc.StatusCode] = None

    def __init__(self, message: str, code: Optional[grpc.StatusCode] = None):
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code
        m = _FIELD.match(message or "")
        self.field = m.group(1) if m else None

    def __repr__(self) -> str:
        code = self.code.name if self.code is not None else None
        return f"{type(self).__name__}(code={code}, message={self.message!r})"


class InvalidArgument(CoevoError, ValueError):
    """A bad spec, genome or value (INVALID_ARGUMENT), or a dict that does not parse."""
    code = grpc.StatusCode.INVALID_ARGUMENT


class NotFound(CoevoError, LookupError):
    """An unknown experiment or candidate (NOT_FOUND)."""
    code = grpc.StatusCode.NOT_FOUND


class FailedPrecondition(CoevoError):
    """A wrong state or a tell that conflicts with an earlier one (FAILED_PRECONDITION)."""
    code = grpc.StatusCode.FAILED_PRECONDITION


class ResourceExhausted(CoevoError):
    """Over one of the server's limits (RESOURCE_EXHAUSTED)."""
    code = grpc.StatusCode.RESOURCE_EXHAUSTED


class Unavailable(CoevoError, ConnectionError):
    """No server there, or it is shutting down (UNAVAILABLE)."""
    code = grpc.StatusCode.UNAVAILABLE


class DeadlineExceeded(CoevoError, TimeoutError):
    """The call took longer than the client's timeout_s (DEADLINE_EXCEEDED)."""
    code = grpc.StatusCode.DEADLINE_EXCEEDED


class Unauthenticated(CoevoError, PermissionError):
    """The server wants a token and the call had none, or one it does not know (UNAUTHENTICATED)."""
    code = grpc.StatusCode.UNAUTHENTICATED


class PermissionDenied(CoevoError, PermissionError):
    """A change to an experiment another token owns (PERMISSION_DENIED)."""
    code = grpc.StatusCode.PERMISSION_DENIED


_BY_CODE: Dict[Optional[grpc.StatusCode], Type[CoevoError]] = {cls.code: cls for cls in (InvalidArgument, NotFound, FailedPrecondition, ResourceExhausted,
                                      Unavailable, DeadlineExceeded, Unauthenticated,
                                      PermissionDenied)}


def from_rpc_error(error: Any) -> CoevoError:
    """The CoevoError for a grpc.RpcError (a grpc.Call): its code's class, its message."""
    code = error.code() if hasattr(error, "code") else None
    details = error.details() if hasattr(error, "details") else None
    message = details or str(error)
    cls = _BY_CODE.get(code)
    if cls is None:
        return CoevoError(message, code)
    return cls(message)
