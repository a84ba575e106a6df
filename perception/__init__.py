"""Surface analysis as pure computation on arrays (Li et al., ICRA 2016). Imports neither py_trees nor drivers.

Entry points: :func:`load_scan` (a recorded scan directory -> :class:`Scan`), :func:`analyze`
(``Scan`` -> :class:`Analysis`, whose ``to_json()`` is the ``ironing-analysis/1`` document),
:class:`AnalysisConfig` (thresholds, ``from_file``), and :func:`perception.figure.save_figure`.
"""

from .analysis import Analysis, Wrinkle, analyze
from .bumps import Bump
from .config import AnalysisConfig
from .errors import ConfigFileError, ModelError, PerceptionError, ScanError, TrainingError
from .scan import DepthView, LightView, Scan, load_scan

__all__ = ["Analysis", "AnalysisConfig", "Bump", "ConfigFileError", "DepthView", "LightView", "ModelError",
           "PerceptionError", "Scan", "ScanError", "TrainingError", "Wrinkle", "analyze", "load_scan"]
