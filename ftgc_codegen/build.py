"""Generate, check and compile: the steps behind `ftgc-gen build` (generate, build and load are separate).

Atomic on disk: a model is generated into a temporary folder beside generated/<model>/ and renamed into place, and a
library is compiled to a temporary name and renamed; both happen under the model's exclusive lock
(build/.locks/<model>.lock, flock), and readers (runtime.load_*) hold the same lock while they verify and load, so
a reader never sees a half-written model and two concurrent builds take turns. Every library has a build record
(<library>.sha256, its content hash) that is checked before the library is opened.
"""

from __future__ import annotations

import contextlib
import filecmp
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from . import paths
from .errors import FtgcError, ManifestMismatch, StaleGenerated
from .manifest import input_hash, read_manifest, verify_files
from .registry import load_model, tree_of


@dataclass
class BuildResult:
    model: str
    regenerated: bool
    compiled: bool
    library: Path


MODEL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def check_model_name(model: object) -> str:
    """A model is named by an identifier (a folder under models/), never by a path."""
    if not isinstance(model, str) or not MODEL_NAME.fullmatch(model):
        raise FtgcError(f"model name {model!r} is not a name (letters, digits and '_', starting with a letter; "
                        "a folder under models/, not a path)")
    return model


def generated_dir(model: str) -> Path:
    return tree_of(check_model_name(model)).generated / model


_held = threading.local()  # per thread: model -> depth, so nested calls (build -> compile) do not lock twice


@contextlib.contextmanager
def model_lock(model: str) -> Iterator[None]:
    """The model's exclusive lock (flock on build/.locks/<model>.lock): builds and loads of one model take turns.
    Re-entrant within a thread; released by the kernel if the process dies, so it is never stale."""
    import fcntl

    depth = getattr(_held, "d", None)
    if depth is None:
        depth = _held.d = {}
    if depth.get(model):
        depth[model] += 1
        try:
            yield
        finally:
            depth[model] -= 1
        return
    path = tree_of(check_model_name(model)).build / ".locks" / f"{model}.lock"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:  # a read-only tree: nothing can write it, so nothing to take turns with
        fd = -1
    try:
        if fd >= 0:
            fcntl.flock(fd, fcntl.LOCK_EX)
        depth[model] = 1
        yield
    finally:
        depth[model] = 0
        if fd >= 0:
            os.close(fd)  # closing releases the flock


def docs_page(model: str) -> Path | None:
    """Where the person-readable page of a model's interface lives (docs/interfaces/MODEL.md of the checkout or the
    user's project; None for a shipped model of an installed package, which never writes into itself)."""
    docs = tree_of(model).interface_docs
    return None if docs is None else docs / f"{model}.md"


def write_docs_page(itf) -> Path | None:
    path = docs_page(itf.model)
    if path is None:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    from .interface import render_markdown

    text = render_markdown(itf)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


def is_up_to_date(model: str) -> bool:
    folder = generated_dir(model)
    if not folder.is_dir():
        return False
    try:
        doc = read_manifest(folder)
        verify_files(folder, doc)
    except FtgcError:
        return False
    return doc.get("source_hash") == input_hash(model)


def regenerate(model: str, folder: Path | None = None) -> Path:
    """Generate into ``folder``; by default into a temporary folder renamed over generated/<model>/ (atomic)."""
    from .codegen import generate

    m = load_model(model)
    if folder is not None:
        generate(m, folder)
        return folder
    target = generated_dir(model)
    with model_lock(model):
        target.parent.mkdir(parents=True, exist_ok=True)
        for stale in target.parent.glob(f".{model}.*-*"):  # left by a killed build (we hold the lock: none runs)
            shutil.rmtree(stale, ignore_errors=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{model}.new-", dir=target.parent))
        try:
            generate(m, tmp)
            tmp.chmod(0o755)
            _swap_into_place(tmp, target)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        # the page a person reads goes with the committed generated/ (build --check compares it)
        write_docs_page(m.interface)
    return target


def _swap_into_place(new: Path, target: Path) -> None:
    """Replace the folder ``target`` by ``new``: one atomic exchange where the kernel offers it (renameat2
    RENAME_EXCHANGE, Linux), else two renames (readers hold the model lock, so they never see the gap)."""
    if target.exists() and _exchange(new, target):
        shutil.rmtree(new)  # now the old content
        return
    old = target.with_name(f".{target.name}.old-{os.getpid()}")
    if target.exists():
        os.rename(target, old)
    os.rename(new, target)
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0


def diff_generated(model: str) -> list[str]:
    """Regenerate into a temporary folder and list every difference from generated/<model>/."""
    current = generated_dir(model)
    with model_lock(model), tempfile.TemporaryDirectory(prefix=f"ftgc-check-{model}-") as tmp:
        fresh = regenerate(model, Path(tmp) / model)
        a = {p.name for p in current.iterdir() if p.is_file()} if current.exists() else set()
        b = {p.name for p in fresh.iterdir() if p.is_file()}
        diffs = [f"generated/{model}/{n} would be created" for n in sorted(b - a)]
        diffs += [f"generated/{model}/{n} is not produced any more" for n in sorted(a - b)]
        # C sources first: they are what changed; headers, wrapper and manifest follow from their hashes
        order = {".c": 0, ".h": 1, ".json": 3}
        changed = sorted((n for n in a & b if not filecmp.cmp(current / n, fresh / n, shallow=False)),
                         key=lambda n: (order.get(Path(n).suffix, 2), n))
        diffs += [f"generated/{model}/{n} differs from what models/ and templates/ produce" for n in changed]
    return diffs


def library_path(model: str, doc: dict | None = None, extra_flags: list[str] | None = None) -> Path:
    doc = doc or read_manifest(generated_dir(model))
    lib = tree_of(model).build / model / f"lib{model}-{doc['c_sources_hash'][:16]}.so"
    if extra_flags:
        lib = lib.with_name(lib.stem + "-" + "".join(f.strip("-")[0] for f in extra_flags) + ".so")
    return lib


def _record(lib: Path) -> Path:
    return lib.with_name(lib.name + ".sha256")


def library_problem(lib: Path) -> str | None:
    """Why ``lib`` must not be opened (missing, no build record, content not the recorded hash), or None."""
    if not lib.is_file():
        return "is missing"
    try:
        want = _record(lib).read_text().strip()
    except (OSError, UnicodeDecodeError):
        return f"has no build record ({_record(lib).name})"
    got = hashlib.sha256(lib.read_bytes()).hexdigest()
    if got != want:
        size = lib.stat().st_size
        return (f"is not the library that was built ({size} bytes, sha256 {got[:12]}, build record {want[:12]}; "
                "truncated or replaced?)")
    return None


def verified_library(model: str, doc: dict, extra_flags: list[str] | None = None) -> Path:
    """The model's compiled library, its content checked against its build record before anything opens it."""
    lib = library_path(model, doc, extra_flags)
    why = library_problem(lib)
    if why:
        raise ManifestMismatch(f"{lib} {why}; run `ftgc-gen build {model}` to compile it again")
    return lib


def include_flags(folder: Path, doc: dict) -> list[str]:
    """-I for the generated folder and for the hand-written C it compiles (the manifest's include_dirs)."""
    out = ["-I", str(folder)]
    for d in doc["layout"].get("include_dirs", []):
        out += ["-I", str(paths.ROOT / d)]
    return out


def compile_library(model: str, extra_flags: list[str] | None = None) -> tuple[Path, bool]:
    """Compile generated/<model> into build/<model>/lib<model>-<c hash>.so; skip if that library exists and matches
    its build record (a truncated, empty or foreign file under the name is compiled again)."""
    with model_lock(model):
        folder = generated_dir(model)
        doc = read_manifest(folder)
        verify_files(folder, doc)  # files and layout: c_sources and cflags are the generated ones
        lib = library_path(model, doc, extra_flags)
        if library_problem(lib) is None:
            return lib, False
        lib.parent.mkdir(parents=True, exist_ok=True)
        cc = os.environ.get("CC", "cc")
        srcs = [str(folder / s) for s in doc["layout"]["c_sources"]]
        tmp = lib.with_suffix(f".tmp{os.getpid()}")
        cmd = [cc, *doc["layout"]["cflags"], *(extra_flags or []), "-shared", "-fPIC", *include_flags(folder, doc),
               "-o", str(tmp), *srcs, "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            tmp.unlink(missing_ok=True)
            first = proc.stderr.strip().splitlines()[0] if proc.stderr.strip() else ""
            raise FtgcError(f"compiling generated/{model} failed: {first} (command: {' '.join(cmd[:8])} ...)")
        rec = _record(lib).with_suffix(f".tmp{os.getpid()}")
        rec.write_text(hashlib.sha256(tmp.read_bytes()).hexdigest() + "\n")
        os.replace(tmp, lib)  # atomic: a half-written library is never loaded
        os.replace(rec, _record(lib))
        return lib, True


def build(model: str, force: bool = False) -> BuildResult:
    with model_lock(model):
        regenerated = False
        if force or not is_up_to_date(model):
            regenerate(model)
            regenerated = True
        else:
            page = docs_page(model)
            if page is not None and not page.exists():
                write_docs_page(load_model(model).interface)
        lib, compiled = compile_library(model)
    return BuildResult(model, regenerated, compiled, lib)


def check_generated(model: str) -> None:
    folder = generated_dir(model)
    with model_lock(model):
        _check_generated(model, folder)


def _check_generated(model: str, folder: Path) -> None:
    if folder.exists():
        try:
            verify_files(folder, read_manifest(folder))  # a hand edit gets its own message
        except FtgcError as exc:
            raise StaleGenerated(str(exc)) from None
    diffs = diff_generated(model)
    from .interface import render_markdown

    page = docs_page(model)
    if page is not None and (not page.exists() or page.read_text() != render_markdown(load_model(model).interface)):
        diffs.append(f"{page.relative_to(tree_of(model).root)} is not what models/{model}/signals.py declares")
    if diffs:
        raise StaleGenerated(f"{diffs[0]}" + (f" (and {len(diffs) - 1} more)" if len(diffs) > 1 else "")
                             + f"; run `ftgc-gen build {model}` and commit generated/{model}")


def clean(model: str) -> None:
    shutil.rmtree(tree_of(model).build / model, ignore_errors=True)
