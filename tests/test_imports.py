"""
Imports point one way: no import cycle in ``sb3_hdc/``, ``envs/`` (installed as ``sb3_hdc.envs``) or
``benchmarks/``, counting imports inside functions too (they only postpone a cycle); ``import sb3_hdc``
makes every env id known; training on CartPole never imports the simulator.
"""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: folder -> the import name its modules have
PACKAGES = {"sb3_hdc": "sb3_hdc", "envs": "sb3_hdc.envs", "benchmarks": "benchmarks"}
ENV_IDS = ("LidarEnv", "LidarAvoid-v0", "LidarTrack-v0", "LidarNav1-v0", "LidarNav2-v0", "LidarNav2Fixed-v0", "GridNav-v0")


def module_names() -> dict[str, Path]:
    modules = {}
    for folder, name in PACKAGES.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join([name, *parts])] = path
    return modules


def _type_checking_blocks(tree: ast.AST) -> set[int]:
    """Line numbers of imports under ``if TYPE_CHECKING:`` (they never run)."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                lines.update(range(child.lineno, (child.end_lineno or child.lineno) + 1))
    return lines


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Our modules that ``module`` imports anywhere in its file (top level or inside functions)."""
    tree = ast.parse(path.read_text())
    skipped = _type_checking_blocks(tree)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skipped:
            continue
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        else:
            continue
        for name in names:
            while name and name not in modules:  # `import a.b.c` of a module c: the deepest of ours
                name = name.rpartition(".")[0]
            if name and name != module:
                found.add(name)
    return found


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_cycles_in_the_library_the_envs_or_the_benchmarks():
    modules = module_names()
    graph = {name: imports_of(name, path, modules) for name, path in modules.items()}
    assert "sb3_hdc.envs.world" in graph and "benchmarks.report" in graph and "sb3_hdc.encoders.registry" in graph
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph))


def test_the_cycle_finder_finds_a_cycle_through_a_function_local_import(tmp_path):
    (tmp_path / "a.py").write_text("import b\n")
    (tmp_path / "b.py").write_text("def f():\n    from a import x\n")
    modules = {"a": tmp_path / "a.py", "b": tmp_path / "b.py"}
    graph = {name: imports_of(name, path, modules) for name, path in modules.items()}
    assert find_cycle(graph) == ["a", "b", "a"]


def run(code: str) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    return result


def test_import_sb3_hdc_registers_every_env_id_without_the_simulator():
    run(
        "import sys\n"
        "import gymnasium as gym\n"
        "import sb3_hdc\n"
        f"for env_id in {ENV_IDS!r}: gym.spec(env_id)  # NameNotFound if not registered\n"
        "assert 'pymunk' not in sys.modules and 'sb3_hdc.envs.world' not in sys.modules\n"
        "gym.make('LidarEnv').reset(seed=0)\n"
        "assert 'pymunk' in sys.modules\n"
    )


def test_hdcq_on_cartpole_imports_no_pymunk():
    run(
        "import sys\n"
        "from sb3_hdc import HDCQ\n"
        "model = HDCQ('HDCPolicy', 'CartPole-v1', learning_starts=20, policy_kwargs=dict(dim=64), seed=0)\n"
        "model.learn(60)\n"
        "model.predict(model.observation_space.sample())\n"
        "assert 'pymunk' not in sys.modules, 'HDCQ on CartPole imported pymunk'\n"
    )


def test_exporting_a_model_imports_no_pymunk(tmp_path):
    run(
        "import sys\n"
        "from sb3_hdc import HDCQ\n"
        "from sb3_hdc.deploy import HDCController, export\n"
        "model = HDCQ('HDCPolicy', 'CartPole-v1', policy_kwargs=dict(dim=64), seed=0)\n"
        f"controller = HDCController.load(export(model, {str(tmp_path / 'cartpole.hdc')!r}))\n"
        "controller.act(model.observation_space.sample())\n"
        "assert 'pymunk' not in sys.modules, 'export imported the simulator'\n"
    )
