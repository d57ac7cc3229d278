"""Every reported metric once: its name, unit, label and which direction is better.

Tables (``evaluate``, ``headroom``, ``report``), figures, the paired CIs, the TensorBoard tags
and ``logger.select`` all read this registry. Adding a metric is two places: its formula in
:mod:`dvs_rg.sim.metrics` (``EpisodeMetrics.as_dict``) and its entry here (docs/METRICS.md
describes it).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Metric:
    """One reported metric (docs/METRICS.md)."""

    name: str
    #: How tables and figures name it.
    label: str
    unit: str = ""
    higher_is_better: bool = False
    #: It counts only vehicles inside the network, so holding traffic outside can improve
    #: it: report ``tts_system`` beside it.
    in_network: bool = False
    #: ``logger.select`` may pick ``best.pt`` by it.
    selectable: bool = False
    #: Drawn in the evaluation's box plots.
    in_figures: bool = False
    #: A column of the learning report (``dvs_rg.report``).
    in_report: bool = True

    @property
    def titled(self) -> str:
        """The label with its unit: ``"TST (veh·s)"``."""
        return f"{self.label} ({self.unit})" if self.unit else self.label


_ALL = (
    Metric("tts_system", "TTS system", "veh·h", selectable=True, in_figures=True),
    Metric("trips", "trips", "veh", higher_is_better=True),
    Metric("tst", "TST", "veh·s", in_network=True, in_figures=True),
    Metric("tst_paper", "TST paper", "veh", in_network=True, in_report=False),
    Metric("awt", "AWT", "s", in_network=True, in_figures=True),
    Metric("bt", "BT", "veh/h", higher_is_better=True, in_figures=True),
    Metric("npc", "NPC", "veh·s", in_network=True, in_figures=True),
    Metric("delay", "delay", "s", in_figures=True),
    Metric("backlog", "backlog", "veh", in_report=False),
    Metric("return", "return", higher_is_better=True, selectable=True),
)
METRICS: dict[str, Metric] = {m.name: m for m in _ALL}

#: What an episode reports (every table's columns but the return), in table order.
EPISODE = tuple(m.name for m in _ALL if m.name != "return")
#: An evaluation table's columns: the episode metrics and the return.
COLUMNS = (*EPISODE, "return")
#: Metrics where larger is better; for every other one, smaller is better.
HIGHER_IS_BETTER = tuple(m.name for m in _ALL if m.higher_is_better)
#: ``logger.select``'s choices (alphabetical) and the sign that makes higher better.
SELECT = {m.name: 1.0 if m.higher_is_better else -1.0 for m in sorted(_ALL, key=lambda m: m.name) if m.selectable}
#: The evaluation figure's box plots: (name, titled label).
BOX_METRICS = tuple((m.name, m.titled) for m in _ALL if m.in_figures)
#: The learning report's columns: the return first, then the episode metrics it shows.
REPORT = ("return", *(m.name for m in _ALL if m.in_report and m.name != "return"))
