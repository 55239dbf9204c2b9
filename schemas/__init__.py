"""twinarm.schemas: the wire contract (msgspec Structs, their JSON Schemas, and the codecs).

Imports nothing of the planner: a controller's environment needs only msgspec.
``messages`` (the Structs) and ``codes`` (the error codes) are public modules, and so is
``generate`` (writes the JSON Schema files); the others are internal (underscore names).
"""

from ._codec import ENCODINGS, JSON, MSGPACK, Codec, decode, encode
from .messages import (
    SCHEMA_VERSION,
    ErrorReply,
    ModelDocument,
    PlanOptions,
    PlanReply,
    PlanRequest,
)

__all__ = [
    "ENCODINGS",
    "JSON",
    "MSGPACK",
    "SCHEMA_VERSION",
    "Codec",
    "ErrorReply",
    "ModelDocument",
    "PlanOptions",
    "PlanReply",
    "PlanRequest",
    "decode",
    "encode",
]
