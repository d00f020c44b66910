# SPDX-License-Identifier: MIT OR Apache-2.0
"""The only module that talks to libshgrain.so.

It finds and loads the library, declares the ctypes signature of every C function the add-on
uses, checks the ABI number when the add-on is enabled, and wraps each call so that a
non-zero status becomes a :class:`ShgrainError` carrying the library's last-error message.
Arrays cross as flat numpy buffers: positions ``float64[3·nv]``, triangles ``uint32[3·nf]``.
"""

import ctypes
import os
from ctypes import POINTER, c_char_p, c_double, c_int, c_size_t, c_uint32, c_uint64, c_void_p

import numpy as np

#: The ABI number this add-on was written against (``SHG_ABI_VERSION`` in shgrain.h).
ABI_VERSION = 1

_LIBNAME = "libshgrain.so"


class ShgrainError(Exception):
    """A libshgrain call failed: ``status`` is the library's status number."""

    def __init__(self, function, status, message):
        self.function = function
        self.status = status
        super().__init__("{}: {} (status {})".format(function, message or "failed", status))


class _Lib:
    """The loaded library: ctypes handle, path, version string and ABI number."""

    def __init__(self, cdll, path):
        self.cdll = cdll
        self.path = path
        self.version = ""
        self.abi = -1


_lib = None


def candidate_paths(hint=""):
    """Where the library is looked for, in order: ``hint`` (the preferences), ``$SHGRAIN_LIB``,
    then ``lib/libshgrain.so`` inside this package (the extension ships it there)."""
    here = os.path.dirname(os.path.abspath(__file__))
    paths = []
    for p in (hint, os.environ.get("SHGRAIN_LIB", "")):
        if p:
            paths.append(p)
    paths.append(os.path.join(here, "lib", _LIBNAME))
    return paths


def loaded():
    """The loaded library, or ``None``."""
    return _lib
