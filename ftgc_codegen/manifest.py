"""manifest.json of a generated folder: what it was made from (input hash) and what it holds (file hashes).

The input hash covers exactly what a model's generated code is made from (input_files): the Python modules its
models/<name>/model.py reaches by import, the data files beside those of them that live in models/, the
generator (ftgc_codegen/codegen.py and what it reaches by import), the templates and the hand-written C. The
imports are found by reading the sources (ast), not listed by hand, so a new import is followed as soon as it is
written.
"""

from __future__ import annotations

import ast
import hashlib
import json
import re
from pathlib import Path

from . import paths
from .errors import FtgcError, ManifestMismatch

MANIFEST_VERSION = 1
# CasADi writes the <model>_casadi.c files, so its version is an input of generated code like the templates. It is
# pinned (pyproject.toml says casadi==CASADI_VERSION; a test holds the two together) rather than hashed at load time:
# generated/ is committed and `build --check` compares it byte for byte, which only means something under one
# CasADi, and hashing the installed version made every committed controller "stale" under another CasADi although
# loading and compiling it does not involve CasADi at all. So the version is compared only where it matters, when
# regenerating (check_casadi), and bumping the pin (this constant) makes every model stale through this file's hash.
CASADI_VERSION = "3.8.2"
GENERATOR = "codegen.py"  # the generator's entry module in ftgc_codegen/; what it imports is found from it
_SKIP_DATA = (".py", ".pyc", ".md")


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_casadi() -> None:
    """Generation refuses another CasADi than the pinned one: its output would differ from the committed code."""
    import casadi as ca  # here, not at import: `ftgc-gen list` checks staleness without loading CasADi

    if ca.__version__ != CASADI_VERSION:
        raise FtgcError(f"generated code is made with CasADi {CASADI_VERSION} (pinned in pyproject.toml), this "
                        f"environment has {ca.__version__}; run `pip install casadi=={CASADI_VERSION}`")


# ---------------------------------------------------------------------------------------------- imports
def _roots() -> list[tuple[str, Path]]:
    """(import name, folder) of the code that is followed: the toolchain (with the shipped models) and a user's
    models folder."""
    from .registry import trees

    return [("ftgc_codegen", paths.PACKAGE)] + [(t.package, t.models) for t in trees() if not t.shipped]


def _module_file(dotted: str) -> Path | None:
    """The file of a module of the toolchain or of a models folder, or None (stdlib, third party)."""
    for pkg, folder in _roots():
        if dotted == pkg or dotted.startswith(pkg + "."):
            base = folder.joinpath(*dotted[len(pkg):].split(".")[1:])
            for cand in (base.with_suffix(".py") if base != folder else None, base / "__init__.py"):
                if cand is not None and cand.is_file():
                    return cand
    return None


def _package_of(path: Path) -> list[str]:
    """The dotted package of a file (for a/b/c.py: a.b; for a/b/__init__.py: a.b as well)."""
    for pkg, folder in _roots():
        if folder in path.parents:
            return pkg.split(".") + list(path.relative_to(folder).parts[:-1])
    return []


_parsed: dict[tuple[Path, int, int], list[Path]] = {}


def _imports_of(path: Path) -> list[Path]:
    """Files of this repository that ``path`` imports anywhere (module level or inside functions).

    ``import a.b`` and ``from a import b`` (b a submodule) give a/b.py; ``from a import name`` gives a's own file.
    The __init__.py of parent packages is not followed: it runs on import but a module that uses a name from it
    imports the package itself, which is followed.
    """
    st = path.stat()
    key = (path, st.st_mtime_ns, st.st_size)
    if key in _parsed:
        return _parsed[key]
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except SyntaxError:
        return []  # the model does not load either; its own file is still hashed
    found: list[Path] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [f for a in node.names if (f := _module_file(a.name)) is not None]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = _package_of(path)
                pkg = pkg[: len(pkg) - node.level + 1]
                base = ".".join(pkg + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for a in node.names:
                sub = _module_file(f"{base}.{a.name}") if a.name != "*" else None
                own = _module_file(base)
                if sub is not None:
                    found.append(sub)
                elif own is not None:
                    found.append(own)
    _parsed[key] = found
    return found


def imported_files(start: list[Path]) -> list[Path]:
    """``start`` and every repository file reachable from it by import, sorted."""
    seen: set[Path] = set()
    todo = [p for p in start if p.is_file()]
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo += [q for q in _imports_of(p) if q not in seen]
    return sorted(seen)


def input_files(model: str) -> list[Path]:
    """Every file the generated code of ``model`` is made from (see the module docstring)."""
    from .registry import tree_of, trees

    mdir = tree_of(model).models / model
    modules = imported_files([mdir / "model.py", paths.PACKAGE / GENERATOR])
    data = set()
    model_dirs = [t.models for t in trees()]
    for d in {p.parent for p in modules if any(m in p.parents for m in model_dirs)}:  # data beside the model code
        data |= {f for f in d.iterdir() if f.is_file() and f.suffix not in _SKIP_DATA}
    other = sorted(paths.TEMPLATES.glob("*.j2")) + sorted(paths.C_SOURCES.glob("*.[ch]"))
    return sorted(set(modules) | data | set(other))


def _key(f: Path, model: str) -> str:
    """A file's name in the manifest: relative to the folder holding the package (ftgc_codegen/...), for a user's
    model relative to its project folder (models/<name>/...)."""
    from .registry import tree_of

    for base in (paths.ROOT, tree_of(model).root):
        if base in f.parents:
            return f.relative_to(base).as_posix()
    return f.as_posix()


def input_digests(model: str) -> dict[str, str]:
    """File key -> sha256 of every input of the model's generated code."""
    return {_key(f, model): file_sha256(f) for f in input_files(model)}


def input_hash(model: str, digests: dict[str, str] | None = None) -> str:
    """sha256 over (path, content hash) of every input of the model's generated code."""
    digests = input_digests(model) if digests is None else digests
    return hashlib.sha256("".join(f"{k} {digests[k]}\n" for k in sorted(digests)).encode()).hexdigest()


def changed_inputs(model: str, doc: dict) -> list[str]:
    """The inputs (repository paths) added, removed or edited since ``doc`` was generated: why it is stale."""
    old, new = doc.get("inputs", {}), input_digests(model)
    return sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))


# ---------------------------------------------------------------------------------------------- manifest
def write_manifest(folder: Path, model: str, src_hash: str, files: dict[str, str], layout: dict,
                   casadi_version: str, shared: dict[str, str] | None = None,
                   inputs: dict[str, str] | None = None) -> Path:
    """``shared``: repository path -> sha256 of hand-written C compiled beside the folder's files; they are part of
    the C sources' hash, so the library's name changes with them."""
    shared = shared or {}
    c_files = {k: v for k, v in files.items() if k.endswith((".c", ".h"))} | shared
    c_hash = hashlib.sha256("".join(f"{k} {c_files[k]}\n" for k in sorted(c_files)).encode()).hexdigest()
    doc = {
        "manifest_version": MANIFEST_VERSION,
        "model": model,
        "source_hash": src_hash,
        "c_sources_hash": c_hash,
        "casadi_version": casadi_version,
        "files": files,
        "inputs": inputs or {},
        "layout": layout,
    }
    path = folder / "manifest.json"
    path.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    return path


def read_manifest(folder: Path) -> dict:
    path = folder / "manifest.json"
    if not path.exists():
        raise ManifestMismatch(f"{path} is missing; run `ftgc-gen build {folder.name}`")
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ManifestMismatch(f"{path} is not valid JSON ({exc.msg}); run `ftgc-gen build {folder.name}`") from None
    except (UnicodeDecodeError, RecursionError):
        raise ManifestMismatch(f"{path} is not a manifest (not UTF-8 JSON); run `ftgc-gen build {folder.name}`") \
            from None
    if not isinstance(doc, dict) or doc.get("manifest_version") != MANIFEST_VERSION or "files" not in doc \
            or doc.get("model") != folder.name:
        raise ManifestMismatch(f"{path} has an unknown format; run `ftgc-gen build {folder.name}`")
    return doc


def layout_hash(layout: dict) -> str:
    """sha256 of the layout (canonical JSON): the generated headers carry it, so an edited layout is refused."""
    return hashlib.sha256(json.dumps(layout, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


_LAYOUT_DEFINE = re.compile(r'#define\s+\w+_LAYOUT_HASH\s+"([0-9a-f]{64})"')


def verify_files(folder: Path, doc: dict) -> None:
    """Every file the manifest lists exists with its recorded hash (a hand edit is refused), and so does the
    hand-written C it compiles (a library built from other solver sources would carry the same name); the manifest's
    layout is the one those files were generated with (verify_layout)."""
    files = doc["files"]
    if not isinstance(files, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
        raise ManifestMismatch(f"{folder / 'manifest.json'} has an unknown format; run `ftgc-gen build {folder.name}`")
    for name, digest in sorted(files.items()):
        p = folder / name
        if Path(name).name != name or name in ("", ".", ".."):
            raise ManifestMismatch(f"{folder / 'manifest.json'} lists {name!r}, not a file of the folder "
                                   f"(edited by hand?); run `ftgc-gen build {folder.name}`")
        if not p.is_file():
            raise ManifestMismatch(f"{p} is missing (listed in manifest.json); run `ftgc-gen build {doc['model']}`")
        if file_sha256(p) != digest:
            raise ManifestMismatch(f"{p} differs from manifest.json (edited by hand?); "
                                   f"run `ftgc-gen build {doc['model']}` to regenerate it")
    verify_layout(folder, doc)  # first: solver_sources below are read from the (then verified) layout
    for rel, digest in sorted(doc["layout"].get("solver_sources", {}).items()):
        p = paths.ROOT / rel
        if not p.exists() or file_sha256(p) != digest:
            raise ManifestMismatch(f"{rel} is {'missing' if not p.exists() else 'not'} what generated/{doc['model']} "
                                   f"was generated with; run `ftgc-gen build {doc['model']}`")


def verify_layout(folder: Path, doc: dict) -> None:
    """The manifest's layout (inputs, outputs, telemetry, C sources, flags, ...) hashes to the value the hashed
    generated headers record: a layout edit can neither compile another file nor resize or relabel a buffer."""
    path = folder / "manifest.json"
    redo = f"run `ftgc-gen build {folder.name}` to regenerate it"
    lay = doc.get("layout")
    if not isinstance(lay, dict):
        raise ManifestMismatch(f"{path} has no layout; {redo}")
    recorded = set()
    for name in sorted(doc["files"]):
        if name.endswith(".h"):
            recorded.update(_LAYOUT_DEFINE.findall((folder / name).read_text(errors="replace")))
    if not recorded:
        raise ManifestMismatch(f"{folder} has no header that records its layout hash (generated by an older ftgc?); "
                               f"{redo}")
    got = layout_hash(lay)
    if recorded != {got}:
        raise ManifestMismatch(f"{path}: its layout (inputs, outputs, telemetry, C sources, ...) is not the one the "
                               f"generated sources were made with (edited by hand?); {redo}")
    srcs = lay.get("c_sources")
    if not (isinstance(srcs, list) and srcs and all(isinstance(s, str) and s in doc["files"] and s.endswith(".c")
                                                    for s in srcs)):
        raise ManifestMismatch(f"{path}: layout c_sources must list generated .c files of the folder; {redo}")
