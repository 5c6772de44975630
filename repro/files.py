"""File helpers shared by every stage: one atomic write (an interrupted write never leaves a half
file, nor a temp file), sha256, and the one error type that means "the user's input is wrong".
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import math
import os
from collections.abc import Iterator
from pathlib import Path


class InputError(ValueError):
    """Bad user input: the CLI prints its one line and exits 2. Anything else is a bug."""


class OptionError(InputError):
    """A bad value of one option, said in the API's words (``budget must be ...``); the CLI says
    it in its own (``--budget must be ...``, ``cli()``): the same check, each caller's names."""

    FLAGS = {"movement": "--corner-rule"}  # where the CLI's flag is not the option's name

    def __init__(self, option: str, text: str):
        super().__init__(f"{option} {text}")
        self.option, self.text = option, text

    def cli(self) -> str:
        flag = self.FLAGS.get(self.option, "--" + self.option.replace("_", "-"))
        return f"{flag} {self.text}"


def sha256_file(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on failure it goes.

    The temp name keeps ``path``'s suffix, since writers such as Keras and matplotlib choose the
    format by it.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path} is a directory, not a file name")
    if path.exists() and not path.is_file():
        raise InputError(f"{path} is not a regular file; refusing to replace it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"cannot create the folder of {path}: {error.strerror}") from None
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{''.join(path.suffixes)}")
    try:
        try:
            yield tmp
        except OSError as error:
            if not _is_write_failure(error, tmp):
                raise  # the writer's own bug (Keras, matplotlib): its traceback, not a user error
            raise InputError(f"cannot write {path}: {error.strerror or error}") from None
        try:
            os.replace(tmp, path)
        except OSError as error:  # a read-only place, a full disk: the user's environment, not a bug
            raise InputError(f"cannot write {path}: {error.strerror or error}") from None
    finally:
        tmp.unlink(missing_ok=True)


# Where the environment refuses a write: a full disk or quota, a read-only place, no permission.
WRITE_FAILURES = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EFBIG}


def _is_write_failure(error: OSError, tmp: Path) -> bool:
    """Whether ``error``, raised while writing ``tmp``, is the file system refusing the write: any
    error on ``tmp`` itself, or one of ``WRITE_FAILURES`` that names no file."""
    if error.filename is None:
        return error.errno in WRITE_FAILURES
    return Path(os.fsdecode(error.filename)).resolve() == tmp.resolve()


def same_file(a, b) -> bool:
    """Whether two paths name one file: the same resolved path, or (links) ``os.path.samefile``."""
    a, b = Path(a), Path(b)
    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # either does not exist (yet)
        return False


def check_output_path(path, suffixes: tuple[str, ...], option: str, inputs=()) -> Path:
    """Refuse, before any work, an output path that ``atomic_path`` could not or should not write,
    or that is one of the command's ``inputs`` (``(option, path)`` pairs): writing it would
    destroy what was read."""
    path = Path(path)
    for name, source in inputs:
        if source is not None and str(source) != "-" and same_file(path, source):
            raise InputError(f"{option} {path} is the {name} file: writing it would replace the input")
    if path.suffix.lower() not in suffixes:
        raise InputError(f"{option} {path}: the file name must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise InputError(f"{option} {path} is a directory, not a file name")
    if path.exists() and not path.is_file():
        raise InputError(f"{option} {path} is not a regular file; refusing to replace it")
    folder = path.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise InputError(f"{option} {path}: cannot write below {folder}")
    return path


def check_output_folder(path, option: str) -> Path:
    """Refuse, before any work, an output folder that is a file or lies below one."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path} is a file; a folder is written there")
    folder = path
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise InputError(f"{option} {path}: {folder} is a file, not a folder")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option} {path}: cannot write below {folder}")
    return path


def atomic_write_bytes(path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())


def atomic_write_json(path, obj) -> None:
    """``obj`` as strict JSON (``json_ready``: a NaN or an infinity is null, never the ``NaN``
    that JSON parsers refuse), written atomically."""
    text = json.dumps(json_ready(obj), indent=2, sort_keys=True, allow_nan=False)
    atomic_write_bytes(path, (text + "\n").encode())


def read_json(path, what: str) -> dict:
    """A JSON file, or an InputError that names the file and what it should have been."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{path} is not a readable {what}: {error}") from None


def json_text(value) -> str:
    """Strict JSON of ``value`` (``json_ready`` first: a NaN or an infinity is null, never the
    ``NaN`` or ``Infinity`` that JSON parsers refuse), as every ``--json`` prints it."""
    return json.dumps(json_ready(value), indent=2, allow_nan=False)


def json_ready(value):
    """JSON-ready: numpy scalars to Python, tuples to lists, NaN to None, int keys to strings."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if hasattr(value, "item") and getattr(value, "shape", None) == ():  # a numpy scalar
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
