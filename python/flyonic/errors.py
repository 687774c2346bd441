"""The exceptions flyonic raises: one class per kind of library error, each also an instance of the
built-in exception that code written before these classes catches (``ValueError``,
``RuntimeError``, ``MemoryError``, ``OSError``). Catch :class:`FlyonicError` for any of them.

=============================  ==================================  =============================
class                          raised for                          also a
=============================  ==================================  =============================
:class:`InvalidConfigError`    a value out of its range, a config  ``ValueError``
                               that does not parse (the message
                               names the field)
:class:`CheckpointError`       a checkpoint that cannot be used    ``ValueError``
                               (not flyonic's, another version,
                               checksum, damaged content)
:class:`DivergenceError`       training whose loss or gradient     ``RuntimeError``
                               became non-finite
:class:`RunDirectoryError`     a run directory that cannot be      ``RuntimeError``
                               used as asked (held by another
                               run, nothing to resume, another
                               config)
:class:`EnvStateError`         a call in the wrong state           ``RuntimeError``
                               (stepping before ``reset``, after
                               the episode ended)
:class:`OutOfMemoryError`      a size whose memory cannot be had   ``MemoryError``
:class:`FlyonicIOError`        a file that cannot be read or       ``OSError``
                               written (:class:`FlyonicFileNot-
                               FoundError` for a missing one, also
                               a ``FileNotFoundError``)
:class:`FlyonicRuntimeError`   anything else                       ``RuntimeError``
=============================  ==================================  =============================
"""


class FlyonicError(Exception):
    """Base of every error of the flyonic library."""


class InvalidConfigError(FlyonicError, ValueError):
    """A value out of its allowed range, or a config that does not parse."""


class CheckpointError(FlyonicError, ValueError):
    """A checkpoint that cannot be used."""


class DivergenceError(FlyonicError, RuntimeError):
    """Training diverged: its loss or gradient became non-finite."""


class RunDirectoryError(FlyonicError, RuntimeError):
    """A run directory that cannot be used as asked."""


class EnvStateError(FlyonicError, RuntimeError):
    """A call in the wrong state, e.g. ``step`` before ``reset``."""


class OutOfMemoryError(FlyonicError, MemoryError):
    """Memory for a size the caller chose cannot be had."""


class FlyonicIOError(FlyonicError, OSError):
    """A file that cannot be read or written."""


class FlyonicFileNotFoundError(FlyonicIOError, FileNotFoundError):
    """A file that does not exist."""


class FlyonicRuntimeError(FlyonicError, RuntimeError):
    """Any other error of the library."""


__all__ = [
    "FlyonicError",
    "InvalidConfigError",
    "CheckpointError",
    "DivergenceError",
    "RunDirectoryError",
    "EnvStateError",
    "OutOfMemoryError",
    "FlyonicIOError",
    "FlyonicFileNotFoundError",
    "FlyonicRuntimeError",
]
