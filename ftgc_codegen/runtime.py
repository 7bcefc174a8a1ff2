"""Load a generated controller and step it: one foreign call per control step on preallocated buffers (SPEC §5).

    from ftgc_codegen import load_controller
    ctrl = load_controller("ref_scalar")
    u = ctrl.step([0.5])

The loader refuses a generated folder whose files differ from manifest.json, a folder that is stale against
models/ and templates/ (unless allow_stale=True), and a library whose compiled-in source hash differs.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from .build import compile_library, generated_dir
from .errors import FtgcError, ManifestMismatch
from .manifest import input_hash, read_manifest, verify_files


class GeneratedController:
    """A loaded controller. step() copies the inputs into a preallocated buffer and makes one ctypes call."""

    def __init__(self, model: str, library: Path, manifest: dict) -> None:
        self.model = model
        self.library = library
        self.manifest = manifest
        lay = manifest["layout"]
        self.input_names: list[str] = lay["inputs"]
        self.output_names: list[str] = lay["outputs"]
        self.telemetry_names: list[str] = lay["telemetry"]
        self.loops: list[dict] = lay["loops"]
        self.dt: float = lay["dt"]
        self._lib = ctypes.CDLL(str(library))
        sh = getattr(self._lib, f"{model}_source_hash")
        sh.restype = ctypes.c_char_p
        if sh().decode() != manifest["source_hash"]:
            raise ManifestMismatch(f"{library} was built from other sources than generated/{model} "
                                   f"(hash {sh().decode()[:12]} vs {manifest['source_hash'][:12]}); rebuild it")
        size = getattr(self._lib, f"{model}_ws_size")
        size.restype = ctypes.c_long
        self._ws = np.zeros((size() + 7) // 8 + 1, dtype=np.float64)  # 8-byte aligned workspace
        self.n_in = len(self.input_names)
        self.n_out = len(self.output_names)
        self._in = np.zeros(self.n_in)
        self._out = np.zeros(self.n_out + len(self.telemetry_names))
        self._init = getattr(self._lib, f"{model}_init")
        self._init.argtypes = [ctypes.c_void_p]
        self._init.restype = None
        self._step = getattr(self._lib, f"{model}_step")
        self._step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        self._step.restype = ctypes.c_int
        self._gain = getattr(self._lib, f"{model}_gain")
        self._gain.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p]
        self._gain.restype = ctypes.c_int
        # Pointers taken once: the per-step call passes these pre-built c_void_p objects.
        self._args = (ctypes.c_void_p(self._ws.ctypes.data), ctypes.c_void_p(self._in.ctypes.data),
                      ctypes.c_void_p(self._out.ctypes.data))
        self.status = 0
        self.reset()

    def reset(self) -> None:
        """Zero the workspace: cold Riccati start, integrators at zero."""
        self._init(self._args[0])

    def step(self, inputs) -> np.ndarray:
        """One control step. Returns a view of the outputs (copy it if you keep it across steps)."""
        self._in[:] = inputs
        self.status = self._step(*self._args)
        return self._out[: self.n_out]

    @property
    def buffer_in(self) -> np.ndarray:
        """The input buffer: write into it and call step_buffer() to skip the copy."""
        return self._in

    def step_buffer(self) -> int:
        self.status = self._step(*self._args)
        return self.status

    @property
    def outputs(self) -> np.ndarray:
        return self._out[: self.n_out]

    @property
    def telemetry(self) -> dict[str, float]:
        return dict(zip(self.telemetry_names, self._out[self.n_out:].tolist()))

    def gain(self, loop: int | str = 0) -> np.ndarray:
        """The last valid gain K (m x n_aug) of a loop."""
        k = loop if isinstance(loop, int) else [lp["loop"] for lp in self.loops].index(loop)
        lay = self.loops[k]
        K = np.zeros(lay["m"] * lay["n_aug"])
        n = self._gain(self._args[0], k, ctypes.c_void_p(K.ctypes.data))
        if n < 0:
            raise FtgcError(f"controller {self.model} has no loop {loop}")
        return K.reshape((lay["m"], lay["n_aug"]), order="F")


def load_controller(model: str, allow_stale: bool = False, extra_flags: list[str] | None = None) -> GeneratedController:
    folder = generated_dir(model)
    if not folder.exists():
        raise FtgcError(f"generated/{model} does not exist; run `ftgc-gen build {model}`")
    doc = read_manifest(folder)
    verify_files(folder, doc)
    if not allow_stale and doc["source_hash"] != input_hash(model):
        raise ManifestMismatch(f"generated/{model} is stale: models/{model}, templates/ or the generator changed "
                               f"since it was generated; run `ftgc-gen build {model}`")
    lib, _ = compile_library(model, extra_flags)
    return GeneratedController(model, lib, doc)
