"""Evaluation of trained policies (Tables 2-5) and the study's tables and figures (Figs. 6-9)."""

from hapticsim.eval.evaluate import EvalResult, LoadedPolicy, ObsRMS, evaluate_policy, load_obs_rms, load_policy

__all__ = ["EvalResult", "LoadedPolicy", "ObsRMS", "evaluate_policy", "load_obs_rms", "load_policy"]
