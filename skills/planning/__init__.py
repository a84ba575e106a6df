"""Planners: analysis targets in, checked and ordered iron / pull actions out (table frame).

Entry points: :func:`plan_iteration` (what one iteration of the mission does: pull or iron, and what is
left), :func:`plan_ironing`, :func:`plan_pulls`. No hardware, no py_trees: dataclasses in, dataclasses out;
the controller is reached through the protocols of :mod:`.checks`.
"""

from .actions import CHECKS, IronAction, ParkAction, PullAction, Rejected, RestAction
from .checks import Reach, ReachCheck, Rect
from .config import MAX_PRESS_DEPTH, PlannerConfig, press_protected
from .ironing import IroningPlan, extend_slide, make_action, plan_ironing, split_wrinkle
from .iteration import IterationPlan, Left, plan_iteration
from .pulls import PullPlan, excess_length, plan_pulls
from .surface import ClothSurface
from .targets import (AnalysisError, BumpTarget, ClothOutline, Targets, WrinkleTarget, bumps_from_analysis,
                      rectangle_outline, wrinkles_from_analysis)

__all__ = [
    "AnalysisError", "BumpTarget", "CHECKS", "ClothOutline", "ClothSurface", "IronAction", "IroningPlan",
    "IterationPlan", "Left", "MAX_PRESS_DEPTH", "ParkAction", "PlannerConfig", "PullAction", "PullPlan", "Reach",
    "ReachCheck", "Rect", "Rejected", "RestAction", "Targets", "WrinkleTarget", "bumps_from_analysis",
    "excess_length", "extend_slide", "make_action", "plan_ironing", "plan_iteration", "plan_pulls",
    "press_protected", "rectangle_outline", "split_wrinkle", "wrinkles_from_analysis",
]
