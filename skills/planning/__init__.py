"""Planners: analysis targets in, checked and ordered iron / pull actions out (table frame).

Entry points: :func:`plan_ironing`, :func:`plan_pulls`. No hardware, no
py_trees: dataclasses in, dataclasses out.
"""

from .actions import IronAction, PullAction, Rejected
from .checks import Reach, ReachCheck, Rect
from .config import MAX_PRESS_DEPTH, PlannerConfig
from .ironing import IroningPlan, extend_slide, make_action, plan_ironing, split_wrinkle
from .pulls import PullPlan, excess_length, plan_pulls
from .targets import AnalysisError, BumpTarget, WrinkleTarget, bumps_from_analysis, wrinkles_from_analysis

__all__ = [
    "AnalysisError", "BumpTarget", "IronAction", "IroningPlan", "MAX_PRESS_DEPTH", "PlannerConfig", "PullAction",
    "PullPlan", "Reach", "ReachCheck", "Rect", "Rejected", "WrinkleTarget", "bumps_from_analysis", "excess_length",
    "extend_slide", "make_action", "plan_ironing", "plan_pulls", "split_wrinkle", "wrinkles_from_analysis",
]
