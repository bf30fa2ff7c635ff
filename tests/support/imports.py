"""What the modules of a package import, read from their source (ast), not by importing them."""

from __future__ import annotations

import ast
from pathlib import Path


def imported_modules(package_dir: Path) -> dict[str, set[str]]:
    """Every absolute module each file of a package imports (relative imports resolved)."""
    return {
        str(path.relative_to(package_dir.parent)): imports_of(path, path.relative_to(package_dir.parent))
        for path in sorted(package_dir.rglob('*.py'))
    }


def imports_of(path: Path, module_path: Path) -> set[str]:
    """Every absolute module the file ``path`` imports; ``module_path`` (a/b/c.py) resolves its relative imports."""
    tree = ast.parse(path.read_text(), str(path))
    here = module_path.with_suffix('').parts
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this file's package
                base = list(here[: -node.level])
                if node.module:
                    names.add('.'.join([*base, node.module]))
                else:  # from . import a: module a of this package
                    names.update('.'.join([*base, alias.name]) for alias in node.names)
            else:
                names.add(node.module or '')
    return names
