"""
The documentation runs: every ```python block of README.md and docs/*.md, page by page.

A page's blocks run in order in one fresh interpreter (``sys.executable``) whose working folder is a
``tmp_path`` folder, so a block may use what an earlier block of the same page made: its names, and
files such as ``demos/avo.npz`` or ``policy.hdc``. Blocks marked ```bash (shell commands) are not run.

The blocks are written as a user types them, with a user's budgets (``learn(50_000)``,
``epochs=20``, ...). The test sets ``SB3_HDC_DOCS_BUDGET`` to a number of steps N, and a prelude that
runs before a page's first block reads it and caps, wherever the page asks for more:

- ``total_timesteps`` of SB3's ``learn`` (``OffPolicyAlgorithm.learn`` and ``OnPolicyAlgorithm.learn``: HDCQ,
  DQN, PPO, rl-zoo3's trials) at N steps;
- ``epochs`` of ``HDCImitation.learn`` and ``max_epochs`` of ``BehaviorCloning`` at 2;
- the episodes that ``sb3_hdc.envs.demonstrations.record`` records at 2.

Without the variable the prelude changes nothing, and a page runs as written. N is 1000: the resume
recipe of docs/algorithms.md checkpoints every 1000 steps and reads the checkpoint back.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BUDGET = 1000  # steps; see the module docstring
LANGUAGES = ("python", "bash")  # python runs; bash is shown, not run

FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<language>[\w+-]*)[ \t]*$")

# Runs in the page's interpreter: the caps of the module docstring, then each block, compiled with the page's
# path and line numbers, so a traceback points at the line of the page.
DRIVER = r"""
import functools, inspect, json, os, sys


def cap(owner, name, argument, limit):
    function = getattr(owner, name)
    signature = inspect.signature(function)

    @functools.wraps(function)
    def capped(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        bound.arguments[argument] = min(bound.arguments[argument], limit)
        return function(*bound.args, **bound.kwargs)

    setattr(owner, name, capped)


if os.environ.get("SB3_HDC_DOCS_BUDGET"):
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from sb3_hdc.envs import demonstrations
    from sb3_hdc.imitation import BehaviorCloning, HDCImitation

    steps = int(os.environ["SB3_HDC_DOCS_BUDGET"])
    cap(OffPolicyAlgorithm, "learn", "total_timesteps", steps)
    cap(OnPolicyAlgorithm, "learn", "total_timesteps", steps)
    cap(HDCImitation, "learn", "epochs", 2)
    cap(BehaviorCloning, "__init__", "max_epochs", 2)
    cap(demonstrations, "record", "n_episodes", 2)

namespace = {"__name__": "__main__"}
for block in json.loads(open(sys.argv[1]).read()):
    print(f"--- {block['page']}:{block['line']}", flush=True)
    source = "\n" * (block["line"] - 1) + block["code"]
    exec(compile(source, block["path"], "exec"), namespace)
"""


def fenced_blocks(page: Path) -> list[dict]:
    """The page's fenced code blocks: language, first line of code (1-based) and the code, dedented."""
    blocks, lines = [], page.read_text().splitlines()
    i = 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if opening is None:
            i += 1
            continue
        indent, end = opening["indent"], i + 1
        while end < len(lines) and lines[end].strip() != "```":
            end += 1
        assert end < len(lines), f"{page.name}:{i + 1}: a code block that never closes"
        body = [line[len(indent) :] if line.startswith(indent) else line for line in lines[i + 1 : end]]
        blocks.append({"language": opening["language"], "line": i + 2, "code": "\n".join(body) + "\n"})
        i = end + 1
    return blocks


def python_blocks(page: Path) -> list[dict]:
    return [block for block in fenced_blocks(page) if block["language"] == "python"]


def page_id(page: Path) -> str:
    return str(page.relative_to(ROOT))


RUNNABLE = [page for page in PAGES if python_blocks(page)]


def test_the_docs_pages_are_there():
    names = {page_id(page) for page in PAGES}
    for name in (
        "README.md",
        "docs/algorithms.md",
        "docs/robot-world.md",
        "docs/on-the-robot.md",
        "docs/reproducing-the-paper.md",
        "docs/scaling-out.md",
    ):
        assert name in names
    assert ROOT / "README.md" in RUNNABLE


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_every_code_block_says_whether_it_runs(page):
    for block in fenced_blocks(page):
        assert block["language"] in LANGUAGES, (
            f"{page_id(page)}:{block['line'] - 1}: a ```{block['language']} block; mark code ```python (it runs in "
            "tests/test_docs.py) or shell commands ```bash (not run)"
        )


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but hyphens and underscores dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)  # no headings inside code blocks
    return {_slug(match) for match in re.findall(r"^#+ (.+)$", text, flags=re.M)}


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_relative_links_lead_to_files_and_headings_that_exist(page):
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        linked = (page.parent / path).resolve() if path else page
        assert linked.exists(), f"{page_id(page)} links to {target}, which does not exist"
        if anchor and linked.suffix == ".md":
            assert anchor in _anchors(linked), f"{page_id(page)} links to {target}: {linked.name} has no such heading"


#: paths the pages name in backticks; placeholders (ALGO, PART, ...) and patterns are not checked
REPOSITORY_PATH = re.compile(r"`((?:sb3_hdc|benchmarks|envs|zoo_configs|tests|docs)/[\w./-]*)`")
PLACEHOLDERS = re.compile(r"\*|\b(?:ALGO|PART|NAME|ENV)\b")
INSTALLED_AS = {"sb3_hdc/envs": "envs", "sb3_hdc/zoo_configs": "zoo_configs"}  # package -> folder of the checkout


@pytest.mark.parametrize("page", PAGES, ids=page_id)
def test_repository_paths_named_exist(page):
    for path in set(REPOSITORY_PATH.findall(page.read_text())):
        if PLACEHOLDERS.search(path):
            continue
        for package, folder in INSTALLED_AS.items():
            if path == package or path.startswith(f"{package}/"):
                path = folder + path[len(package) :]
        assert (ROOT / path).exists(), f"{page_id(page)} names {path}, which the checkout does not have"


@pytest.mark.parametrize("page", RUNNABLE, ids=page_id)
def test_python_blocks_run(page, tmp_path):
    blocks = [
        {"page": page_id(page), "path": str(page), "line": block["line"], "code": block["code"]}
        for block in python_blocks(page)
    ]
    (tmp_path / "blocks.json").write_text(json.dumps(blocks))
    (tmp_path / "run_blocks.py").write_text(DRIVER)
    env = {
        **os.environ,
        "SB3_HDC_DOCS_BUDGET": str(BUDGET),
        "MPLBACKEND": "Agg",
        "MPLCONFIGDIR": str(tmp_path / "matplotlib"),
    }
    work = tmp_path / "work"
    work.mkdir()
    result = subprocess.run(
        [sys.executable, str(tmp_path / "run_blocks.py"), str(tmp_path / "blocks.json")],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, f"{page_id(page)}: a block failed\n{result.stdout[-4000:]}\n{result.stderr[-8000:]}"


def test_the_readme_main_job_is_a_command_sb3_hdc_takes():
    """The README's first command ends in an ``sb3-hdc compare`` call: its arguments must parse as written (the
    job itself takes minutes; tests/test_cli.py runs compare, in parallel too, on a small budget)."""
    import shlex

    from sb3_hdc.cli import build_parser

    text = (ROOT / "README.md").read_text()
    line = next(line for line in text.splitlines() if "sb3-hdc compare" in line and line.startswith("python3 -m venv"))
    argv = shlex.split(line.split(".venv/bin/sb3-hdc", 1)[1])
    args = build_parser().parse_args(argv)
    assert (args.command, args.env, args.timesteps, args.seeds, args.n_jobs) == (
        "compare",
        "LidarNav2Fixed-v0",
        12_000,
        (0, 1, 2),
        2,
    )
