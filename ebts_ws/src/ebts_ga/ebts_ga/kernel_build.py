"""Build time only (the packages' setup.py): numba kernels compiled ahead of time into extension modules.

Why ahead of time: a process that runs numba's just-in-time kernels, even
from numba's cache, first imports numba and sets up its compiler, about
1 CPU s (numba, its registries, scipy.linalg), in every worker, world,
agent of a fingertip and tool. The compiled modules import in milliseconds
and need no numba at run time. They hold the same machine code on every
host of an architecture: numba's AOT compiler targets the architecture's
generic CPU (baseline x86-64, no AVX), and its fused multiply-adds call
libm's ``fma``, which is exactly rounded in hardware or not
(docs/determinism.md).

A kernel source module (``kernels/*.py`` beside a package's setup.py, not
installed) defines its kernels with ``numba.njit`` and names the ones to
export, with their numba signatures, in ``EXPORTS``. ``ALLOCATES = False``
there says that no kernel allocates an array, so the module is built without
numba's runtime (one C++ compile less). A compiled kernel checks how many
arguments it gets, not the dtype or dimensions of an array (it reads the
memory as the signature's type): callers pass exactly the exported types.
"""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path
from typing import Any

from setuptools import Extension
from setuptools.command.build_ext import build_ext


def kernel_extension(source: Path, module: str) -> Extension:
    """The extension module ``module`` (dotted name) of the kernels that ``source`` exports."""
    with warnings.catch_warnings():  # pycc is "pending deprecation" since numba 0.57; it is pinned (requirements.txt)
        warnings.simplefilter('ignore')
        from numba.pycc import CC

    kernels = kernel_source(source)
    compiler = CC(module.rpartition('.')[2], source_module=kernels)
    compiler.use_nrt = getattr(kernels, 'ALLOCATES', True)  # numba's runtime, only where a kernel allocates arrays
    for name, signature in kernels.EXPORTS.items():
        compiler.export(name, signature)(getattr(kernels, name).py_func)
    extension: Extension = compiler.distutils_extension()
    extension.name = module
    return extension


def kernel_source(source: Path) -> Any:
    """The kernel source module at ``source`` (not an installed module: loaded from its file), with its EXPORTS."""
    spec = importlib.util.spec_from_file_location(f'kernel_source_{source.stem}', source)
    assert spec is not None and spec.loader is not None, source
    kernels = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(kernels)
    return kernels


class BuildKernels(build_ext):
    """setuptools' build_ext that first has numba write the kernels' object file of each kernel extension."""

    def build_extension(self, ext: Any) -> None:
        """Compile ``ext``'s kernels with numba when it is a kernel extension, then build it as usual."""
        prepare = getattr(ext, '_prepare_object_files', None)  # numba's hook (numba.pycc.cc._CCExtension)
        if prepare is not None:
            prepare(self)
        super().build_extension(ext)
