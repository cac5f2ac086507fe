"""What the commands share: the error console and exit codes, warnings as one line each, progress,
the summary table, the batch options."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ddarm.batch.jobs import Backend
from ddarm.batch.rows import failures
from ddarm.cli.tables import is_records, records, text
from ddarm.errors import DdarmError, InputError, OutputsInterruptedError, RunInterruptedError
from ddarm.plant import DdarmWarning

# emoji off: ":abc:" in a message (an address, a key) prints as written, never as an emoji
err = Console(stderr=True, emoji=False)


#: Writing into a folder that holds files ddarm did not write (ddarm.results.outputs).
ForceOption = Annotated[
    bool,
    typer.Option(
        "--force",
        help="write into an output folder that holds files ddarm did not write: ddarm's files "
        "go beside them, and none of them is replaced or deleted (a file of a name ddarm "
        "writes is refused, --force or not)",
    ),
]


@contextmanager
def ddarm_warnings() -> Iterator[None]:
    """ddarm's own warnings (:class:`~ddarm.plant.DdarmWarning`) printed as `warning:` lines
    when the block ends; any other warning goes its usual way."""

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DdarmWarning)
        try:
            yield
        finally:
            ours = [w for w in caught if issubclass(w.category, DdarmWarning)]
            for w in caught:
                if w not in ours:
                    warnings.showwarning(w.message, w.category, w.filename, w.lineno)

    seen = set()
    for w in ours:
        if str(w.message) not in seen:
            seen.add(str(w.message))
            # text, not markup: a message may quote a file's "[/]" or a key's "[0]"
            err.print(f"[bold yellow]warning:[/] {escape(str(w.message))}", highlight=False,
                      soft_wrap=True)  # fmt: skip


#: Runs whose simulated duration exceeds this get a progress bar [s].
PROGRESS_MIN_DURATION_S = 5.0


def fail(exc: DdarmError) -> typer.Exit:
    interrupted = isinstance(exc, RunInterruptedError | OutputsInterruptedError)
    code = 2 if isinstance(exc, InputError) else 130 if interrupted else 1
    # the message is text, not markup: "ddarm[cluster]" or a key's "[0]" must print as written
    err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, markup=True,
              soft_wrap=True)  # fmt: skip
    return typer.Exit(code)


def say(text: str) -> None:
    """One line of text to the terminal as written: no markup, highlighting or emoji."""
    err.print(text, markup=False, highlight=False, emoji=False, soft_wrap=True)


#: The exit code of a run that completed but is not stable, under --require-stable.
EXIT_UNSTABLE = 3


def why_unstable(m: dict[str, Any]) -> str:
    """The metrics that made `stable` false (docs/guide/outputs.md: the three conditions)."""
    # lazy: defers mujoco, numba, pinocchio, scipy
    from ddarm.results.metrics import MAX_CONTACT_LOSSES

    why = []
    if m.get("contact_losses", 0) > MAX_CONTACT_LOSSES:
        why.append(f"{m['contact_losses']} contact losses (at most {MAX_CONTACT_LOSSES})")
    held = [s for s in m.get("segments", []) if s.get("decays") is False]
    if held:
        at = ", ".join(f"{s['start_s']:g} s" for s in held)
        why.append(f"the force oscillation does not decay in the hold from {at}")
    return "; ".join(why) or "the run did not complete"


def unstable(name: str, m: dict[str, Any]) -> typer.Exit:
    err.print(
        f"[bold red]unstable:[/] {name} completed but is not stable: {why_unstable(m)} "
        f"(exit {EXIT_UNSTABLE}, --require-stable)",
        highlight=False,
        markup=True,
        soft_wrap=True,
    )
    return typer.Exit(EXIT_UNSTABLE)


def _bar(label: str, count: str, total: int, disable: bool = False) -> Progress:
    """A transient progress bar on stderr: the label, the bar, ``count`` and the time left."""
    return Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        TextColumn(count),
        TimeRemainingColumn(),
        console=err,
        transient=True,
        disable=disable,
    )


@contextmanager
def progress_bar(scenario: Any, n_ticks: int) -> Iterator[Callable[[int, int], None] | None]:
    """A progress bar over a run's ticks on a terminal, for a run long enough to want one."""
    if not (scenario.duration_s > PROGRESS_MIN_DURATION_S and err.is_terminal):
        yield None
        return
    with _bar(escape(scenario.name), "{task.percentage:>3.0f}%", n_ticks) as bar:
        task = bar.add_task("run", total=n_ticks)
        yield lambda k, n: bar.update(task, completed=k)


def written(out_dir: Path) -> str:
    """What a run's output folder holds, for the closing line."""
    names = ["run.npz", "summary.json"]
    if (out_dir / "plots").is_dir():
        names.append("plots/")
    names += sorted(p.name for p in out_dir.glob("*.rrd"))
    return f"outputs in {out_dir}/ ({', '.join(names)})"


def print_summary(summary: dict, out_dir: Path) -> None:
    rtf = summary["real_time_factor"]
    head = [
        ("simulated", f"{summary['sim_time_s']:.3f} s"),
        ("wall time", f"{summary['wall_time_s']:.2f} s"),
        ("real-time factor", f"{rtf:.1f}" if rtf else "–"),
    ]
    print_table(f"{summary['scenario']} ({summary['status']})", head, summary["metrics"])
    err.print(written(out_dir), markup=False)


def print_table(title: str, head: list[tuple[str, str]], values: dict) -> None:
    """A summary as a two-column table (numbers to 4 significant figures with their units, no
    Python reprs), and each list of records in it (a run's segments) or table of values (its
    sliding or perception metrics) as a table of its own."""

    t = Table(title=escape(title), show_header=False)
    for k, v in head:
        t.add_row(k, v)
    nested = []
    for k, v in values.items():
        if is_records(v):
            nested.append((k, v, True))
            t.add_row(k, f"{len(v)}, below")
        elif isinstance(v, Mapping) and v:
            nested.append((k, [v], False))
            t.add_row(escape(k), "below")
        else:
            t.add_row(escape(k), escape(text(k, v)))
    err.print(t)
    for k, v, numbered in nested:
        err.print(records(k, v, numbered))


@contextmanager
def counting(label: str, total: int) -> Iterator[Callable[[int, int], None]]:
    """A bar counting points done of `total` with an ETA, on a terminal's stderr (sweep,
    map, robustness); yields the `progress(done, n)` callback their runners take."""
    with _bar(label, "{task.completed}/{task.total}", total, not err.is_terminal) as bar:
        task = bar.add_task(label, total=total)
        yield lambda k, _n: bar.update(task, completed=k)


#: How many points of a sweep, map or robustness suite run at once.
WorkersOption = Annotated[
    int | None,
    typer.Option(
        help="worker processes (default: all cores); with --backend ray, the tasks in "
        "flight (default: twice the cluster's CPUs)"
    ),
]


#: Where a sweep, map or robustness suite runs (see ddarm.batch.cluster).
BackendOption = Annotated[
    str,
    typer.Option(
        help="local (worker processes, the default) or ray (tasks on a Ray cluster: "
        "pip install 'ddarm[cluster]')"
    ),
]


AddressOption = Annotated[
    str | None,
    typer.Option(
        help="the Ray cluster's HOST:PORT (default: RAY_ADDRESS, else a local Ray instance)"
    ),
]


def backend_of(kind: str, address: str | None) -> Backend:
    return Backend(kind, address)


def exit_on_failures(rows: list[dict[str, Any]], keys: list[str], require_stable: bool) -> None:
    """Exit 1 where points failed other than by going unstable (a law that raised, a worker
    that died), saying how many; else 3 where, under --require-stable, points are unstable."""

    _, failed = failures(rows)
    if failed:
        where = "; ".join(
            ", ".join(f"{k.rsplit('.', 1)[-1]} = {r.get(k)}" for k in keys)
            + (f" ({r['error']})" if r.get("error") else "")
            for r in failed[:20]
        )
        more = f"; and {len(failed) - 20} more" if len(failed) > 20 else ""
        err.print(f"error: {len(failed)} of {len(rows)} points failed: {where}{more}",
                  highlight=False, markup=False, emoji=False, soft_wrap=True)  # fmt: skip
        raise typer.Exit(1)
    if require_stable and any(not r.get("stable", False) for r in rows):
        raise typer.Exit(EXIT_UNSTABLE)
