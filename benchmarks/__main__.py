"""
``python -m benchmarks``: the benchmark scripts of this checkout, each with the first line of its
docstring. A script is a module of the package run as ``python -m benchmarks.NAME`` (it has a
``__main__`` block, or is a package with a ``__main__`` module: ``report``); the shared modules (``common``,
``seeds``) are none. Nothing is imported: the scripts are read, not run.
"""

import ast
from pathlib import Path

FOLDER = Path(__file__).resolve().parent


def _runs_as_main(tree: ast.Module) -> bool:
    """Whether a module has an ``if __name__ == "__main__":`` block."""
    for node in tree.body:
        test = node.test if isinstance(node, ast.If) else None
        if isinstance(test, ast.Compare) and isinstance(test.left, ast.Name) and test.left.id == "__name__":
            if any(isinstance(c, ast.Constant) and c.value == "__main__" for c in test.comparators):
                return True
    return False


def scripts() -> dict[str, str]:
    """Each script's name and the first line of its docstring, by name."""
    found = {}
    for path in sorted(FOLDER.glob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        if path.stem != "__main__" and _runs_as_main(tree):
            found[path.stem] = (ast.get_docstring(tree) or "").strip().split("\n", 1)[0]
    for package in sorted(path.parent for path in FOLDER.glob("*/__main__.py")):  # a script that is a package (report)
        tree = ast.parse((package / "__init__.py").read_text(), str(package))
        found[package.name] = (ast.get_docstring(tree) or "").strip().split("\n", 1)[0]
    return dict(sorted(found.items()))


def main() -> None:
    listed = scripts()
    width = max(map(len, listed))
    for name, line in listed.items():
        print(f"{name:{width}}  {line}")
    print("\nrun one from the repository root: python -m benchmarks.NAME [--help]")


if __name__ == "__main__":
    main()
