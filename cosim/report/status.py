"""How a run ended, in one word and a colour: the one classification the report's banner, its
variants table, the index and ``cosim run``'s summary all use.

* **ok** (green): ``completed`` -- reached the stop time, recorded at least one signal, and its
  metrics hook (if any) succeeded; or ``completed early`` -- the FMU asked to stop (FMI
  ``terminateSimulation`` / ``fmi2Terminated``), a success, with the time it stopped as a note.
* **warn** (amber): ``completed with warnings`` -- it ran to the end but recorded nothing, its
  metrics hook raised, its ``run.json`` lists ``warnings``, or its files could not all be read;
  and any status this module does not know (the reason is shown).
* **bad** (red): ``failed``, ``interrupted``, or ``stopped unexpectedly`` (``run.json`` still
  says ``running``: the process was killed mid-run; what it recorded is still shown).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

OK, WARN, BAD = "ok", "warn", "bad"
_RANK = {OK: 0, WARN: 1, BAD: 2}
#: the words of a stop reason that mean the FMU ended the run itself (a success)
FMU_STOP = "stopped by the fmu"


@dataclass(frozen=True)
class Verdict:
    """``level``: ok / warn / bad; ``label``: what the banner and the tables say; ``reasons``:
    why it is not plain ``completed`` (empty when it is)."""

    level: str
    label: str
    reasons: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return self.level == OK

    @property
    def partial(self) -> bool:
        """Not to be compared with the others (it did not run its whole course)."""
        return self.level == BAD or self.label in ("recording ends early", "unknown status")


def worst(levels: Iterable[str]) -> str:
    return max(levels, key=lambda lv: _RANK.get(lv, 1), default=OK)


def _num(value) -> float | None:
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def classify(
    meta: dict, *, signals: int, rows: int, metrics: dict | None = None, problems: Iterable[str] = ()
) -> Verdict:
    """The verdict on one run from its ``run.json`` (``meta``), how many signals and rows it
    recorded, its metrics (``metrics_error`` when the hook raised) and what could not be read."""
    status = str(meta.get("status") or "") or "unknown"
    reason = str(meta.get("stop_reason") or "")
    time = meta.get("time") or {}
    stop, step = _num(time.get("stop")), _num(time.get("step")) or 0.0
    at = _num(meta.get("stopped_at"))
    where = f" at t = {at:g} s" if at is not None else ""
    if status == "failed":
        return Verdict(BAD, "failed", (f"failed{where}: {reason or 'no reason recorded'}",))
    if status == "interrupted":
        return Verdict(BAD, "interrupted", (f"interrupted{where}: {reason or 'by the user'}",))
    if status in ("running", "incomplete"):  # incomplete: 'running' and its writer is gone
        last = f" (last recorded t = {at:g} s)" if at is not None else ""
        return Verdict(
            BAD,
            "stopped unexpectedly",
            (
                f"run.json still says 'running': the run ended without finishing, e.g. the process "
                f"was killed{last}",
            ),
        )
    warnings = [str(w) for w in meta.get("warnings") or []]
    problems = [str(p) for p in problems]
    if status != "completed":
        why = f"unknown status {status!r}" + (f": {reason}" if reason else "")
        if status == "unknown" and not meta:
            why = "no run.json: how the run ended is unknown"
        return Verdict(WARN, "unknown status", _unique([why, *problems, *warnings]))
    notes: list[str] = []
    label, level = "completed", OK
    empty = signals == 0 or rows == 0
    early = not empty and stop is not None and at is not None and at < stop - max(step, 1e-9) * 0.5
    if early and FMU_STOP in reason.lower():
        label = "completed early"
        notes.append(f"stopped by the FMU at t = {at:g} s of {stop:g} s (a requested stop, not a failure)")
    elif early:
        label, level = "recording ends early", WARN
        notes.append(
            f"completed, but the recording ends at t = {at:g} s of {stop:g} s"
            + (f" ({reason})" if reason and reason != "reached stop time" else "")
        )
    trouble: list[str] = []
    if empty:
        trouble.append("recorded nothing" + ("" if signals else ": no signal was recorded"))
    error = (metrics or {}).get("metrics_error")
    if error:
        trouble.append(f"metrics hook failed: {error}")
        warnings = [w for w in warnings if str(error) not in w]  # run.json may repeat it
    trouble += problems + warnings
    if trouble:
        level = WARN
        if label != "recording ends early":
            label = "completed with warnings"
    return Verdict(level, label, _unique(notes + trouble))


def _unique(items: Iterable[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(i for i in items if i))


def classify_results(results, metrics: dict | None = None) -> Verdict:
    """The verdict on a :class:`cosim.results.Results` (a run in memory or read from disk)."""
    return classify(
        results.meta,
        signals=len(results.names),
        rows=int(results.time.size),
        metrics=metrics,
        problems=getattr(results, "problems", ()),
    )


#: the page's (and the index's) word for each level
STATUS_WORD = {OK: "completed", WARN: "completed with warnings", BAD: "failed"}


def folder_verdicts(results) -> dict[str, Verdict]:
    """Variant name -> verdict, for every variant of a :class:`cosim.results.ResultsFolder`."""
    metrics = results.metrics or {}
    return {v.name: classify_results(v, metrics.get(v.name)) for v in results.variants}


def overall(verdicts: dict[str, Verdict], notes: Iterable[str] = ()) -> str:
    """The page's level: the worst variant's; amber at least when there are notes."""
    level = worst(v.level for v in verdicts.values())
    return worst([level, WARN]) if list(notes) else level
