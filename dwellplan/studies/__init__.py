"""Studies behind the notebooks, a study a module, each returning typed results.

A notebook prints them and draws them with :mod:`planner.plotting`.

- :mod:`.tables`: the paper's numbers, Markdown tables, comparison rows;
- :mod:`.reproduction`: the paper's Sections VII and VIII (notebooks 01 and 04);
- :mod:`.comparison`: the NLP against the paper's design, sweeps and Monte Carlo (02, 03);
- :mod:`.geometry`: the geometries (05);
- :mod:`.tracking`: the tracking front (06);
- :mod:`.moving`: a moving region's online certificates (07);
- :mod:`.own_dynamics`: a user's own drift (08);
- :mod:`.geometry_table`: the README's geometry table, each built-in through ``optimize``
  (``python -m dwellplan.studies.geometry_table``; not imported here, so that ``-m`` runs it
  cleanly).

Every number a notebook shows is computed here (or in ``planner`` and ``sim``); the notebooks
only call these functions, print their results and draw them.

Examples
--------
>>> from dwellplan import studies
>>> print(studies.markdown_table([{"design": "nlp", "share": 0.49071}]))
| design | share |
|---|---|
| nlp | 0.491 |
"""

from .tables import (PAPER_RESULTS, PACKAGED_RESULTS, paper_results, format_value, markdown_table,
                     comparison_rows)
from .reproduction import (DwellTimes, dwell_times, stable_end_z, reproduction_rows, MinDwellGap,
                           min_dwell_gap, ChatterSummary, chatter_summary, appendix_cap,
                           experiment_rows)
from .comparison import (transition_gap, share_upper_bound, Sweep, speed_sweep, PhaseMargins,
                         switch_margins, RunRecord, MonteCarlo, monte_carlo)
from .geometry import (nlp_geometry_rows, geometry_rows, smoothing_peaks)
from .tracking import (FrontPoint, TrackingFront, FRONT_DESIGNS, tracking_front)
from .own_dynamics import (growth_dwell, own_dynamics_rows)
from .moving import (online_certificates)

__all__ = [
    "PAPER_RESULTS", "PACKAGED_RESULTS", "paper_results", "format_value", "markdown_table",
    "comparison_rows", "DwellTimes", "dwell_times", "stable_end_z", "reproduction_rows",
    "MinDwellGap", "min_dwell_gap", "ChatterSummary", "chatter_summary", "appendix_cap",
    "experiment_rows", "transition_gap", "share_upper_bound", "Sweep", "speed_sweep",
    "PhaseMargins", "switch_margins", "RunRecord", "MonteCarlo", "monte_carlo",
    "nlp_geometry_rows", "geometry_rows", "smoothing_peaks", "FrontPoint", "TrackingFront",
    "FRONT_DESIGNS", "tracking_front", "growth_dwell", "own_dynamics_rows",
    "online_certificates",
]
