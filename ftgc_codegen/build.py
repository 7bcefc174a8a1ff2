"""Generate, check and compile: the steps behind `ftgc-gen build` (generate, build and load are separate)."""

from __future__ import annotations

import filecmp
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from . import paths
from .errors import FtgcError, StaleGenerated
from .manifest import input_hash, read_manifest, verify_files
from .registry import load_model, tree_of


@dataclass
class BuildResult:
    model: str
    regenerated: bool
    compiled: bool
    library: Path


def generated_dir(model: str) -> Path:
    return tree_of(model).generated / model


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
    try:
        doc = read_manifest(folder)
        verify_files(folder, doc)
    except FtgcError:
        return False
    return doc.get("source_hash") == input_hash(model)


def regenerate(model: str, folder: Path | None = None) -> Path:
    from .codegen import generate

    target = folder or generated_dir(model)
    m = load_model(model)
    generate(m, target)
    if folder is None:  # the page a person reads goes with the committed generated/ (build --check compares it)
        write_docs_page(m.interface)
    return target


def diff_generated(model: str) -> list[str]:
    """Regenerate into a temporary folder and list every difference from generated/<model>/."""
    current = generated_dir(model)
    with tempfile.TemporaryDirectory(prefix=f"ftgc-check-{model}-") as tmp:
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


def library_path(model: str, doc: dict | None = None) -> Path:
    doc = doc or read_manifest(generated_dir(model))
    return tree_of(model).build / model / f"lib{model}-{doc['c_sources_hash'][:16]}.so"


def include_flags(folder: Path, doc: dict) -> list[str]:
    """-I for the generated folder and for the hand-written C it compiles (the manifest's include_dirs)."""
    out = ["-I", str(folder)]
    for d in doc["layout"].get("include_dirs", []):
        out += ["-I", str(paths.ROOT / d)]
    return out


def compile_library(model: str, extra_flags: list[str] | None = None) -> tuple[Path, bool]:
    """Compile generated/<model> into build/<model>/lib<model>-<c hash>.so; skip if that file exists."""
    folder = generated_dir(model)
    doc = read_manifest(folder)
    verify_files(folder, doc)
    lib = library_path(model, doc)
    if extra_flags:
        lib = lib.with_name(lib.stem + "-" + "".join(f.strip("-")[0] for f in extra_flags) + ".so")
    if lib.exists():
        return lib, False
    lib.parent.mkdir(parents=True, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    srcs = [str(folder / s) for s in doc["layout"]["c_sources"]]
    tmp = lib.with_suffix(f".tmp{os.getpid()}")
    cmd = [cc, *doc["layout"]["cflags"], *(extra_flags or []), "-shared", "-fPIC", *include_flags(folder, doc),
           "-o", str(tmp), *srcs, "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        first = proc.stderr.strip().splitlines()[0] if proc.stderr.strip() else ""
        raise FtgcError(f"compiling generated/{model} failed: {first} (command: {' '.join(cmd[:8])} ...)")
    os.replace(tmp, lib)  # atomic: a half-written library is never loaded
    return lib, True


def build(model: str, force: bool = False) -> BuildResult:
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
