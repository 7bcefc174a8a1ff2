"""What one invocation of a campaign did: the runner fills it, the report and the CLI read it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class Summary:
    campaign: str
    out: Path
    total: int
    skipped: int  # already in the results when this invocation started
    executed: int
    remaining: int  # left for a later invocation (--limit)
    wall_s: float
    workers: int
    counts: dict[str, dict[str, int]] = field(default_factory=dict)  # controller -> outcome -> n
    report: Path | None = None
    flying_s: float = 0.0  # from the first task submitted to the last row (cluster start and probes excluded)

    @property
    def runs_per_minute(self) -> float:
        return 60.0 * self.executed / self.wall_s if self.executed and self.wall_s > 0 else 0.0

    @property
    def flying_runs_per_minute(self) -> float:
        """Throughput once the workers are up: what batching and workers keeping their libraries decide."""
        return 60.0 * self.executed / self.flying_s if self.executed and self.flying_s > 0 else 0.0

    def to_json(self) -> dict[str, Any]:
        return {"campaign": self.campaign, "out": str(self.out), "runs_total": self.total,
                "runs_skipped_done": self.skipped, "runs_executed": self.executed,
                "runs_remaining": self.remaining, "wall_s": round(self.wall_s, 3), "workers": self.workers,
                "runs_per_minute": round(self.runs_per_minute, 3),
                "flying_s": round(self.flying_s, 3), "outcomes": self.counts,
                "report": str(self.report) if self.report else None}
