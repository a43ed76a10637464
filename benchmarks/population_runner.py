"""The population benchmark's process runner and statistics (``bench_population.py``).

Each draw of :mod:`liftsim.sweep.population` is solved by
``population_worker.py`` in a fresh process per tree under test (the working
tree, or a git revision exported with ``git archive``); the parent measures the
process's whole wall time, kills it past a hard limit, then runs the
independent plausibility check on a solved lift. Records stream to
``OUT/<tree>/results.jsonl``; :func:`report` turns them into the side-by-side
tables.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from population_worker import OPTIONS_ENV

from liftsim.sweep.population import Draw, pair_verdict

REPO = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).with_name("population_worker.py")
#: The independent checker; in CI it sits beside the repository.
PLAUSIBILITY = REPO.parent / "shared" / "tools" / "plausibility_check.py"
#: Outcomes in which the solver ran (the timing statistics are over these).
RAN = ("solved", "infeasible", "solver_error", "time_limit", "killed")
OUTCOMES = ("solved", "refused", "infeasible", "solver_error", "time_limit", "killed",
            "crashed", "invalid")


@dataclass(frozen=True)
class Tree:
    """A liftsim source tree under test.

    Attributes:
        name: ``new`` or ``baseline`` (the results folder's name)
        path: the folder holding the ``liftsim`` package
        label: what it is, e.g. ``working tree`` or ``ca13356``
    """

    name: str
    path: Path
    label: str


def export_revision(ref: str, root: Path) -> Tree:
    """The git revision ``ref`` as a source tree under ``root`` (kept for reruns).

    ``git archive`` leaves ``models/`` and ``scenarios/`` at the top, where the
    wheel maps them to ``liftsim.models`` and ``liftsim.scenarios``; links inside
    the package do the same, or the editable install would serve the working
    tree's model to the old code.
    """
    sha = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", f"{ref}^{{commit}}"],
                         check=True, capture_output=True, text=True).stdout.strip()
    dest = root / f"src-{sha[:10]}"
    if not (dest / "liftsim" / "__init__.py").is_file():
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix="export-", dir=root))
        archive = subprocess.Popen(["git", "-C", str(REPO), "archive", sha],
                                   stdout=subprocess.PIPE)
        subprocess.run(["tar", "-x", "-C", str(tmp)], stdin=archive.stdout, check=True)
        if archive.wait() != 0:
            raise RuntimeError(f"git archive {sha} failed")
        for name in ("models", "scenarios"):
            if (tmp / name).is_dir() and not (tmp / "liftsim" / name).exists():
                (tmp / "liftsim" / name).symlink_to(Path("..") / name)
        shutil.rmtree(dest, ignore_errors=True)
        tmp.rename(dest)
    return Tree("baseline", dest, ref)


#: Processes of a C compiler (liftsim compiles its kernels once per problem shape).
COMPILERS = {"cc", "gcc", "clang", "cc1", "as", "ld", "collect2", "tcc"}
#: Longest extra time a worker gets past the hard limit for building kernels [s]: a
#: problem shape's kernels take one to two minutes, and a build killed half-way is
#: lost, so every later lift of that shape would start it again and be killed too.
BUILD_GRACE = 900.0
#: How often the parent looks for a compiler in the worker's session [s].
POLL_S = 2.0


def _compiling(session: int) -> bool:
    """Whether a C compiler runs in the worker's session (``ps -s``)."""
    ps = subprocess.run(["ps", "-o", "comm=", "-s", str(session)], capture_output=True,
                        text=True)
    return any(name.strip() in COMPILERS for name in ps.stdout.splitlines())


def _run(cmd: Sequence[str], env: dict[str, str], timeout: float, build_grace: float = 0.0
         ) -> tuple[int | None, str, float, bool]:
    """Run a command in its own session.

    With ``build_grace``, the time a compiler was seen running counts twice
    (CasADi writes the C source before the compiler starts) towards an extension
    of ``timeout``, at most ``build_grace``.

    Returns:
        (exit code or None if killed, output, wall [s], whether it built kernels).
    """
    t0 = time.perf_counter()
    proc = subprocess.Popen(list(cmd), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env, start_new_session=True)
    building = 0.0
    while True:
        try:
            out, _ = proc.communicate(timeout=POLL_S if build_grace > 0 else timeout)
            return proc.returncode, out, time.perf_counter() - t0, building > 0
        except subprocess.TimeoutExpired:
            if build_grace > 0 and _compiling(proc.pid):
                building += POLL_S
            if time.perf_counter() - t0 > timeout + min(build_grace, 2 * building):
                break
    # Its own process group: the worker and any compiler it started, nothing else.
    os.killpg(proc.pid, signal.SIGKILL)
    out, _ = proc.communicate()
    return None, out, time.perf_counter() - t0, building > 0


def _result_line(output: str) -> dict[str, Any]:
    for line in reversed(output.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    return {}


def plausibility(solution: Path, urdf: Path) -> dict[str, Any] | None:
    """The independent check of a solved lift; None when the checker is absent."""
    if not PLAUSIBILITY.is_file():
        return None
    code, out, _, _ = _run([sys.executable, str(PLAUSIBILITY), str(solution), str(urdf)],
                           dict(os.environ), 300.0)
    lines = [line for line in out.splitlines() if line.strip()]
    summary = next((line for line in reversed(lines) if line.startswith("plausibility:")),
                   lines[-1] if lines else "")
    failed = summary.split("fails:", 1)[1].strip().split(", ") if "fails:" in summary else []
    return {"passed": code == 0, "failed": failed if code != 0 else [], "summary": summary}


def run_case(draw: Draw, tree: Tree, out: Path, time_limit: float, hard_limit: float,
             cache_dir: Path | None = None, folder: Path | None = None,
             options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Solve one draw in a fresh process of one tree; the record to store.

    ``time_limit`` 0 means none; ``folder`` defaults to ``out/<tree>/<id>``;
    ``options`` adds ``Options`` fields to those of ``--option``.
    """
    folder = folder or out / tree.name / draw.id
    folder.mkdir(parents=True, exist_ok=True)
    case = folder / "case.json"
    case.write_text(json.dumps({"id": draw.id, "inputs": draw.inputs()}, indent=1))
    env = dict(os.environ, PYTHONPATH=str(tree.path))
    if options:
        env[OPTIONS_ENV] = json.dumps(json.loads(env.get(OPTIONS_ENV) or "{}") | options)
    if cache_dir is not None:
        env["LIFTSIM_CACHE_DIR"] = str(cache_dir / tree.name)
    code, output, wall, waited = _run(
        [sys.executable, str(WORKER), "solve", str(tree.path), str(case), str(folder),
         repr(time_limit)], env, hard_limit, build_grace=BUILD_GRACE)
    (folder / "worker.log").write_text(output)
    record: dict[str, Any] = {"id": draw.id, "tree": tree.name, "tree_label": tree.label,
                              "description": draw.description(), "draw": draw.to_dict()}
    if code is None:
        record |= {"outcome": "killed", "status": "killed", "success": False,
                   "message": f"killed after the hard limit of {hard_limit:g} s"}
    else:
        found = _result_line(output)
        record |= found or {"outcome": "crashed", "status": "crashed", "success": False,
                            "message": f"no result line (exit {code}): {output[-300:]}"}
    record["wall_s"] = wall
    if waited:
        record["compiled"] = True
    if record.get("liftsim_file") and not str(record["liftsim_file"]).startswith(
            str(tree.path.resolve())):
        record |= {"outcome": "crashed", "success": False,
                   "message": f"imported liftsim from {record['liftsim_file']}, "
                              f"not from {tree.path}"}
    if record.get("outcome") == "solved":
        _, post_out, _, _ = _run([sys.executable, str(WORKER), "post", str(tree.path), str(case),
                               str(folder)], env, 600.0)
        record |= {k: v for k, v in _result_line(post_out).items() if k != "process_s"}
        urdf = folder / "human.urdf"
        record["plausibility"] = (plausibility(folder / "solution.json", urdf)
                                  if urdf.is_file() else {"passed": False, "failed": ["no urdf"],
                                                          "summary": post_out[-300:]})
    return record


def load_records(path: Path) -> list[dict[str, Any]]:
    """The records of a results.jsonl; a line cut by an interruption is skipped."""
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def warm_up(draws: Sequence[Draw], trees: Sequence[Tree], out: Path,
            cache_dir: Path | None = None, echo: Callable[[str], None] = print) -> None:
    """Solve a few draws per tree untimed, so that their kernels are built and cached.

    liftsim compiles a problem shape's kernels once (a minute or more each) and the
    time limit runs during the build, so on an empty cache the first lifts would
    stop at the limit for that alone. A user's cache is warm after the first lifts;
    these records go to ``warmup.jsonl``, not into the statistics. Each draw is
    also solved without atlas starts, which builds the coarse pass's shapes: the
    lifts that reach it are rare, and three lifts of session 24's runs built
    them inside their solve and stopped at the limit for that alone.
    """
    for t in trees:
        for d in draws:
            for suffix, options in (("", None), ("-cold", {"atlas_starts": 0})):
                record = run_case(d, t, out, 0.0, 3600.0, cache_dir,
                                  folder=out / t.name / "warmup" / f"{d.id}{suffix}",
                                  options=options)
                with (out / t.name / "warmup.jsonl").open("a") as fh:
                    fh.write(json.dumps(record) + "\n")
                build = record.get("build_time_s", 0.0)
                echo(f"[warm-up{suffix}] {t.name:8s} {_line(record)}  build {build:.0f} s")


def run_all(draws: Sequence[Draw], trees: Sequence[Tree], out: Path, time_limit: float,
            hard_limit: float, jobs: int = 1, resume: bool = False,
            cache_dir: Path | None = None, echo: Callable[[str], None] = print) -> None:
    """Run every draw on every tree, interleaved, streaming to ``out/<tree>/results.jsonl``.

    Draw by draw, both trees in turn: a stopped run then has the same draws for both.
    """
    done = {t.name: {r["id"] for r in load_records(out / t.name / "results.jsonl")}
            if resume else set() for t in trees}
    todo = [(d, t) for d in draws for t in trees if d.id not in done[t.name]]
    lock = threading.Lock()
    finished = [0]

    def one(item: tuple[Draw, Tree]) -> None:
        d, t = item
        record = run_case(d, t, out, time_limit, hard_limit, cache_dir)
        with lock:
            path = out / t.name / "results.jsonl"
            with path.open("a") as fh:
                fh.write(json.dumps(record) + "\n")
                fh.flush()
                os.fsync(fh.fileno())
            finished[0] += 1
            echo(f"[{finished[0]}/{len(todo)}] {t.name:8s} {_line(record)}")

    if jobs <= 1:
        for item in todo:
            one(item)
    else:
        with ThreadPoolExecutor(jobs) as pool:
            list(pool.map(one, todo))


def _line(r: dict[str, Any]) -> str:
    text = f"{r['id']:11s} {r.get('outcome', '?'):12s} {r.get('wall_s', float('nan')):6.1f} s"
    if r.get("outcome") in RAN and "solver_time_s" in r:
        text += f"  solver {r['solver_time_s']:5.1f} s {r.get('iterations', 0):4d} it"
    if r.get("outcome") == "refused":
        text += f"  {r.get('refused_rule')} ({r.get('refusal_s', 0):.2f} s)"
    if r.get("blocking") and r.get("outcome") != "solved":
        text += f"  blocking {r['blocking']}"
    plaus = r.get("plausibility")
    if plaus:
        text += "  plausible" if plaus["passed"] else f"  IMPLAUSIBLE {','.join(plaus['failed'])}"
    return text


# -- statistics ---------------------------------------------------------------------------
def _stats(values: Iterable[float]) -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return "-"
    return f"{np.median(v):.1f} / {np.percentile(v, 95):.1f} / {v.max():.1f}"


def _share(n: int, total: int) -> str:
    return f"{100 * n / total:.0f} % ({n})" if total else "-"


def _top(counter: Counter, k: int = 3) -> str:
    return ", ".join(f"{name} {n}" for name, n in counter.most_common(k)) or "-"


def pair_verdicts(records: Sequence[dict[str, Any]]) -> list[Any]:
    """The monotone verdict of every twin whose original was also run."""
    by_id = {r["id"]: r for r in records}
    out = []
    for r in records:
        original_id = r["draw"].get("twin_of")
        if original_id and original_id in by_id:
            o = by_id[original_id]
            out.append(pair_verdict(Draw.from_dict(o["draw"]), Draw.from_dict(r["draw"]), o, r))
    return out


def summary_rows(records: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    """(row label, value) of one tree's summary, in report order."""
    n = len(records)
    by = Counter(r.get("outcome", "?") for r in records)
    refused = [r for r in records if r.get("outcome") == "refused"]
    ran = [r for r in records if r.get("outcome") in RAN]
    solved = [r for r in records if r.get("outcome") == "solved"]
    plaus = [r["plausibility"] for r in solved if r.get("plausibility")]
    layout = [r["layout_violation_m"] for r in solved if "layout_violation_m" in r]
    verdicts = Counter(v.verdict for v in pair_verdicts(records))
    refusal_s = [r.get("refusal_s") for r in refused]
    rows = [
        ("lifts run", str(n)),
        ("refused by the static check", _share(len(refused), n)),
        ("  reasons", _top(Counter(r.get("refused_rule") for r in refused))),
        ("  refusal time median [s]",
         f"{np.median(refusal_s):.2f}" if refusal_s else "-"),
        ("solved", _share(by["solved"], n)),
        ("infeasible", _share(by["infeasible"], n)),
        ("  blocking rule", _top(Counter(r.get("blocking") for r in records
                                         if r.get("outcome") == "infeasible"))),
        ("solver error", _share(by["solver_error"], n)),
        ("stopped at the time limit", _share(by["time_limit"], n)),
        ("killed (hard limit)", _share(by["killed"], n)),
        ("crashed / invalid", _share(by["crashed"] + by["invalid"], n)),
        ("solver time [s] med/p95/max", _stats(r.get("solver_time_s") for r in ran)),
        ("iterations med/p95/max", _stats(r.get("iterations") for r in ran)),
        ("build time [s] med/p95/max", _stats(r.get("build_time_s") for r in ran)),
        ("whole process [s] med/p95/max", _stats(r.get("wall_s") for r in ran)),
        ("  lifts that compiled kernels",
         str(sum((r.get("build_time_s") or 0) > 5 or bool(r.get("compiled")) for r in ran))),
        ("plausible (of solved)", _share(sum(p["passed"] for p in plaus), len(plaus))),
        ("  failing checks", _top(Counter(f for p in plaus for f in p["failed"]))),
        ("dense layout violation [mm] med/max",
         f"{1e3 * np.median(layout):.1f} / {1e3 * max(layout):.1f}" if layout else "-"),
        ("monotone pairs pass/fail/n.a.",
         f"{verdicts['pass']} / {verdicts['fail']} / {verdicts['n/a']}"),
    ]
    return rows


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], markdown: bool) -> str:
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(str(c).replace("|", "/") for c in row) + " |"
                  for row in rows]
        return "\n".join(lines)
    widths = [max(len(str(row[i])) for row in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True))
                     .rstrip() for row in [header, *rows])


def report(out: Path, markdown: bool = False) -> str:
    """The side-by-side report of every tree's results under ``out``."""
    meta = json.loads((out / "run.json").read_text()) if (out / "run.json").is_file() else {}
    trees = [name for name in ("new", "baseline") if (out / name / "results.jsonl").is_file()]
    records = {t: load_records(out / t / "results.jsonl") for t in trees}
    labels = meta.get("labels", {})
    head = "# " if markdown else ""
    parts = [f"{head}Population benchmark: seed {meta.get('seed', '?')}, "
             f"{meta.get('count', '?')} draws and their twins, time limit "
             f"{meta.get('time_limit', '?')} s, {meta.get('jobs', '?')} job(s)"
             + "".join(f", {k} = {v}" for k, v in (meta.get("options") or {}).items())]
    header = ["", *[f"{t} ({labels.get(t, '?')})" for t in trees]]
    summaries = {t: summary_rows(records[t]) for t in trees}
    if trees:
        rows = [[label, *[summaries[t][i][1] for t in trees]]
                for i, (label, _) in enumerate(summaries[trees[0]])]
        parts.append(_table(header, rows, markdown))
    verdicts = {t: {v.twin: v for v in pair_verdicts(records[t])} for t in trees}
    twins = sorted(set().union(*[set(v) for v in verdicts.values()])) if trees else []
    if twins:
        parts.append(f"{'## ' if markdown else ''}Monotone pairs")
        rows = [[twin, *[(f"{verdicts[t][twin].verdict}: {verdicts[t][twin].reason}"
                          if twin in verdicts[t] else "-") for t in trees]] for twin in twins]
        parts.append(_table(["twin", *trees], rows, markdown))
    for t in trees:
        slow = sorted(records[t], key=lambda r: -r.get("wall_s", 0.0))[:10]
        parts.append(f"{'## ' if markdown else ''}Slowest 10 ({t})")
        rows = [[r["id"], r.get("outcome", "?"), f"{r.get('wall_s', 0):.1f}",
                 f"{r['solver_time_s']:.1f}" if "solver_time_s" in r else "-",
                 str(r.get("iterations", "-")),
                 r["description"].split(": ", 1)[1]] for r in slow]
        parts.append(_table(["id", "outcome", "wall [s]", "solver [s]", "iter", "lift"],
                            rows, markdown))
    for t in trees:
        bad = [r for r in records[t] if r.get("plausibility") and not r["plausibility"]["passed"]]
        if bad:
            parts.append(f"{'## ' if markdown else ''}Implausible lifts ({t})")
            parts.append(_table(["id", "check"], [[r["id"], r["plausibility"]["summary"]]
                                                  for r in bad], markdown))
    return "\n\n".join(parts) + "\n"
